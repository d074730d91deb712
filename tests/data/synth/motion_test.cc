#include "data/synth/motion.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/util/error.h"

namespace hair4d::synth {
namespace {

constexpr int kStrands = 1500;
constexpr int kFrames = 30;
constexpr double kMaxRelativeLengthChange = 1e-6;
constexpr double kMaxStepDisplacement_m = 0.01;   // per 10 ms frame: 1 m/s
constexpr double kMaxSecondDifference_m = 0.004;  // per frame^2 (40 m/s^2): smooth paths
constexpr double kRootTolerance_m = 1e-9;
constexpr double kRateTolerance = 1e-4;  // relative, finite differences

HairModel SmallModel() {
  HairOptions o;
  o.strand_count = kStrands;
  o.seed = 3;
  return GenerateHair(o);
}

std::vector<HairFrame> Simulate(const HairModel& model, int frames) {
  StrandSimulator sim(model, HeadMotionOptions(), DynamicsOptions(), 100.0);
  std::vector<HairFrame> out;
  for (int f = 0; f < frames; ++f) out.push_back(sim.Frame(f));
  return out;
}

class StrandMotion : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    model_ = new HairModel(SmallModel());
    frames_ = new std::vector<HairFrame>(Simulate(*model_, kFrames));
  }
  static void TearDownTestSuite() {
    delete frames_;
    delete model_;
  }
  static HairModel* model_;
  static std::vector<HairFrame>* frames_;
};
HairModel* StrandMotion::model_ = nullptr;
std::vector<HairFrame>* StrandMotion::frames_ = nullptr;

TEST_F(StrandMotion, SegmentsAreInextensible) {
  const HairModel& m = *model_;
  double worst = 0;
  for (const HairFrame& f : *frames_) {
    for (int i = 0; i < m.StrandCount(); ++i) {
      for (int k = m.offsets[i]; k + 1 < m.offsets[i + 1]; ++k) {
        const double rest = (m.rest_points[k + 1] - m.rest_points[k]).norm();
        const double now = (f.points[k + 1] - f.points[k]).norm();
        worst = std::max(worst, std::fabs(now - rest) / rest);
      }
    }
  }
  EXPECT_LT(worst, kMaxRelativeLengthChange);
}

TEST_F(StrandMotion, MaterialPointsMoveSmoothly) {
  const std::vector<HairFrame>& f = *frames_;
  double max_step = 0, max_second = 0;
  for (size_t t = 1; t < f.size(); ++t) {
    for (size_t k = 0; k < f[t].points.size(); ++k) {
      max_step = std::max(max_step, (f[t].points[k] - f[t - 1].points[k]).norm());
      if (t >= 2)
        max_second = std::max(
            max_second, (f[t].points[k] - 2 * f[t - 1].points[k] + f[t - 2].points[k]).norm());
    }
  }
  EXPECT_LT(max_step, kMaxStepDisplacement_m);
  EXPECT_LT(max_second, kMaxSecondDifference_m);
  EXPECT_GT(max_step, 1e-4) << "the scene should move";
}

TEST_F(StrandMotion, RootsRigidTipsLagRelativeToHead) {
  const HairModel& m = *model_;
  double root_motion = 0, tip_motion = 0, mid_motion = 0;
  for (const HairFrame& f : *frames_) {
    const Eigen::Isometry3d head_from_world = f.world_from_head.inverse();
    for (int i = 0; i < m.StrandCount(); ++i) {
      const int b = m.offsets[i], n = m.StrandSize(i);
      root_motion =
          std::max(root_motion, (head_from_world * f.points[b] - m.rest_points[b]).norm());
      mid_motion += (head_from_world * f.points[b + n / 2] - m.rest_points[b + n / 2]).norm();
      tip_motion += (head_from_world * f.points[b + n - 1] - m.rest_points[b + n - 1]).norm();
    }
  }
  const double samples = static_cast<double>(frames_->size()) * m.StrandCount();
  EXPECT_LT(root_motion, kRootTolerance_m);
  EXPECT_GT(tip_motion / samples, 1e-3) << "tips should lag by more than 1 mm on average";
  EXPECT_GT(tip_motion, 1.5 * mid_motion);
}

TEST_F(StrandMotion, PointsStayOutsideHead) {
  const HairModel& m = *model_;
  for (const HairFrame& f : *frames_) {
    const Eigen::Isometry3d head_from_world = f.world_from_head.inverse();
    for (size_t k = 0; k < f.points.size(); ++k)
      ASSERT_FALSE(m.head.Contains(head_from_world * f.points[k])) << "point " << k;
  }
}

TEST_F(StrandMotion, DeterministicAndIndependentOfQueries) {
  StrandSimulator sim(*model_, HeadMotionOptions(), DynamicsOptions(), 100.0);
  const HairFrame direct = sim.Frame(kFrames - 1);  // no intermediate queries
  EXPECT_TRUE(
      std::equal(direct.points.begin(), direct.points.end(), frames_->back().points.begin()));
}

TEST(HeadMotion, AmplitudeAndRatesMatchTheSinusoids) {
  const HeadMotionOptions m;
  double max_yaw = 0;
  for (int k = 0; k < 400; ++k) {
    const double t = k * 0.01;
    const HeadState s = HeadStateAt(m, t);
    const Eigen::Vector3d z = s.world_from_head.linear() * Eigen::Vector3d::UnitZ();
    max_yaw = std::max(max_yaw, std::fabs(std::atan2(z.x(), z.z())));
    // Angular acceleration = derivative of the angular velocity.
    const double h = 1e-5;
    const Eigen::Vector3d fd =
        (HeadStateAt(m, t + h).angular_velocity - HeadStateAt(m, t - h).angular_velocity) / (2 * h);
    EXPECT_LT((fd - s.angular_acceleration).norm(),
              kRateTolerance * std::max(1.0, s.angular_acceleration.norm()));
    // Angular velocity = derivative of the rotation: R' R^T = [w]x.
    const Eigen::Matrix3d rd = (HeadStateAt(m, t + h).world_from_head.linear() -
                                HeadStateAt(m, t - h).world_from_head.linear()) /
                               (2 * h);
    const Eigen::Matrix3d w = rd * s.world_from_head.linear().transpose();
    const Eigen::Vector3d omega(w(2, 1), w(0, 2), w(1, 0));
    EXPECT_LT((omega - s.angular_velocity).norm(),
              kRateTolerance * std::max(1.0, s.angular_velocity.norm()));
  }
  EXPECT_LE(max_yaw, m.yaw_amplitude_rad + 1e-3);
  EXPECT_GT(max_yaw, 0.8 * m.yaw_amplitude_rad);
  EXPECT_LE(m.yaw_amplitude_rad, 15.0 * M_PI / 180.0);
}

TEST(MotionOptions, ValidateNamesTheField) {
  HeadMotionOptions m;
  m.yaw_amplitude_rad = 1.0;
  try {
    m.Validate();
    FAIL() << "no error";
  } catch (const OptionsError& e) {
    EXPECT_EQ(std::string(e.what()),
              "HeadMotionOptions.yaw_amplitude_rad: 1 is outside [0, 30 deg]");
  }
  DynamicsOptions d;
  d.tip_frequency_hz = 100;
  try {
    d.Validate();
    FAIL() << "no error";
  } catch (const OptionsError& e) {
    EXPECT_EQ(std::string(e.what()),
              "DynamicsOptions.tip_frequency_hz: 100 is outside (0, root_frequency_hz]");
  }
  d = DynamicsOptions();
  d.substeps_per_frame = 0;
  EXPECT_THROW(StrandSimulator(SmallModel(), HeadMotionOptions(), d, 100.0), OptionsError);
}

}  // namespace
}  // namespace hair4d::synth
