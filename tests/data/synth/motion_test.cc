#include "data/synth/motion.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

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

// Tip deviation from the rigid head motion and the plausibility checks of one preset over
// a whole second (a full yaw period of the fast preset).
struct PresetMotion {
  double max_tip_m = 0, mean_tip_m = 0, max_root_m = 0, worst_length = 0;
  int inside = 0;
};

PresetMotion SimulatePreset(const HairModel& m, HeadMotionPreset preset) {
  constexpr int kPresetFrames = 100;
  StrandSimulator sim(m, HeadMotionPresetOptions(preset), DynamicsOptions(), 100.0);
  PresetMotion r;
  for (int t = 0; t < kPresetFrames; ++t) {
    const HairFrame f = sim.Frame(t);
    const Eigen::Isometry3d head_from_world = f.world_from_head.inverse();
    for (int i = 0; i < m.StrandCount(); ++i) {
      const int b = m.offsets[i], n = m.StrandSize(i);
      r.max_root_m =
          std::max(r.max_root_m, (head_from_world * f.points[b] - m.rest_points[b]).norm());
      const double tip = (head_from_world * f.points[b + n - 1] - m.rest_points[b + n - 1]).norm();
      r.max_tip_m = std::max(r.max_tip_m, tip);
      r.mean_tip_m += tip;
      for (int k = b; k + 1 < b + n; ++k) {
        const double rest = (m.rest_points[k + 1] - m.rest_points[k]).norm();
        r.worst_length = std::max(r.worst_length,
                                  std::fabs((f.points[k + 1] - f.points[k]).norm() - rest) / rest);
        r.inside += m.head.Contains(head_from_world * f.points[k + 1]) ? 1 : 0;
      }
    }
  }
  r.mean_tip_m /= static_cast<double>(kPresetFrames) * m.StrandCount();
  return r;
}

// The fast preset: segments keep their length, no point enters the head, roots stay rigid,
// tips lag behind the rigid motion more than with the slow preset, by a bounded amount.
TEST(FastHeadMotion, StrandsStayPlausible) {
  constexpr double kMaxTipDeviation_m = 0.12;
  constexpr double kMinMeanTipDeviation_m = 0.005;
  const HairModel m = SmallModel();
  const PresetMotion slow = SimulatePreset(m, HeadMotionPreset::kSlow);
  const PresetMotion fast = SimulatePreset(m, HeadMotionPreset::kFast);
  std::printf("tip deviation from rigid, max / mean: slow %.1f / %.1f mm, fast %.1f / %.1f mm\n",
              1e3 * slow.max_tip_m, 1e3 * slow.mean_tip_m, 1e3 * fast.max_tip_m,
              1e3 * fast.mean_tip_m);
  EXPECT_LT(fast.worst_length, kMaxRelativeLengthChange);
  EXPECT_EQ(fast.inside, 0);
  EXPECT_LT(fast.max_root_m, kRootTolerance_m);
  EXPECT_LT(fast.max_tip_m, kMaxTipDeviation_m);
  EXPECT_GT(fast.mean_tip_m, kMinMeanTipDeviation_m) << "tips should lag";
  EXPECT_GT(fast.mean_tip_m, 2.0 * slow.mean_tip_m);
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
  m.yaw_amplitude_rad = 1.5;
  try {
    m.Validate();
    FAIL() << "no error";
  } catch (const OptionsError& e) {
    EXPECT_EQ(std::string(e.what()),
              "HeadMotionOptions.yaw_amplitude_rad: 1.5 is outside [0, 60 deg]");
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

TEST(MotionOptions, NodAmplitudeAndFrequenciesAreChecked) {
  HeadMotionOptions m;
  m.yaw_amplitude_rad = 60.0 * M_PI / 180.0;  // the largest allowed
  EXPECT_NO_THROW(m.Validate());
  m.nod_amplitude_rad = 0.6;
  try {
    m.Validate();
    FAIL() << "no error";
  } catch (const OptionsError& e) {
    EXPECT_EQ(std::string(e.what()),
              "HeadMotionOptions.nod_amplitude_rad: 0.6 is outside [0, 30 deg]");
  }
  m = HeadMotionOptions();
  m.yaw_frequency_hz = 6;
  EXPECT_THROW(m.Validate(), OptionsError);
}

// Peak angular speed of the yaw over a period, sampled every 0.1 ms.
double PeakYawSpeedDegS(const HeadMotionOptions& m) {
  double peak = 0;
  for (int k = 0; k < 20000; ++k)
    peak = std::max(peak, std::fabs(HeadStateAt(m, k * 1e-4).angular_velocity.y()));
  return peak * 180.0 / M_PI;
}

TEST(HeadMotionPreset, SlowIsTheOldDefaults) {
  const HeadMotionOptions slow = HeadMotionPresetOptions(HeadMotionPreset::kSlow);
  const HeadMotionOptions defaults;
  EXPECT_EQ(slow.yaw_amplitude_rad, 12.0 * M_PI / 180.0);
  EXPECT_EQ(slow.yaw_frequency_hz, 0.7);
  EXPECT_EQ(slow.nod_amplitude_rad, 5.0 * M_PI / 180.0);
  EXPECT_EQ(slow.nod_frequency_hz, 1.1);
  EXPECT_EQ(slow.nod_phase_rad, defaults.nod_phase_rad);
  EXPECT_EQ(slow.pivot_m, defaults.pivot_m);
  EXPECT_EQ(ParseHeadMotionPreset("slow", "--head-motion"), HeadMotionPreset::kSlow);
}

TEST(HeadMotionPreset, FastTurnsAt280DegreesPerSecond) {
  constexpr double kPeakYawSpeed_deg_s = 45.0 * 2.0 * M_PI;  // A 2 pi f = 282.7
  constexpr double kSpeedTolerance_deg_s = 0.5;
  const HeadMotionOptions fast = HeadMotionPresetOptions(ParseHeadMotionPreset("fast", "--x"));
  EXPECT_NO_THROW(fast.Validate());
  EXPECT_NEAR(fast.yaw_amplitude_rad * 180.0 / M_PI, 45.0, 1e-12);
  EXPECT_EQ(fast.yaw_frequency_hz, 1.0);
  EXPECT_NEAR(PeakYawSpeedDegS(fast), kPeakYawSpeed_deg_s, kSpeedTolerance_deg_s);
  EXPECT_NEAR(PeakYawSpeedDegS(HeadMotionOptions()), 12.0 * 2.0 * M_PI * 0.7,
              kSpeedTolerance_deg_s);
  try {
    ParseHeadMotionPreset("rapid", "--head-motion");
    FAIL() << "no error";
  } catch (const OptionsError& e) {
    EXPECT_EQ(std::string(e.what()), "--head-motion: 'rapid' is not one of slow, fast");
  }
}

}  // namespace
}  // namespace hair4d::synth
