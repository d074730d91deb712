#include "data/synth/rig_presets.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/io/rig_json.h"
#include "core/util/error.h"

namespace hair4d::synth {
namespace {

constexpr double kMinDistance_m = 0.7;
constexpr double kMaxDistance_m = 1.0;
constexpr double kMaxAxisMiss_m = 0.08;  // optical axes pass this close to the head centre

TEST(RigPresets, FourConvergingCamerasAtCaptureDistance) {
  for (RigPreset preset : {RigPreset::kFront, RigPreset::kBack, RigPreset::kCheckerboard}) {
    const Rig rig = MakeRig(preset, 640, 480);
    ASSERT_EQ(rig.cameras.size(), 4u);
    EXPECT_DOUBLE_EQ(rig.frame_rate_hz, 100.0);
    EXPECT_NO_THROW(ValidateRig(rig, "preset"));
    for (const Camera& cam : rig.cameras) {
      const double d = cam.Center().norm();
      EXPECT_GE(d, kMinDistance_m) << cam.name;
      EXPECT_LE(d, kMaxDistance_m) << cam.name;
      // Distance from the head centre to the optical axis.
      const Eigen::Vector3d c = cam.Center(), a = cam.OpticalAxis();
      const double miss = (c - c.dot(a) * a).norm();
      EXPECT_LT(miss, kMaxAxisMiss_m) << cam.name;
      const std::optional<Eigen::Vector2d> p = cam.Project(Eigen::Vector3d::Zero());
      ASSERT_TRUE(p.has_value());
      EXPECT_TRUE(cam.InImage(*p)) << cam.name;
    }
  }
}

TEST(RigPresets, BaselinesAreNotAllHorizontal) {
  const Rig rig = MakeRig(RigPreset::kFront, 640, 480);
  double max_vertical = 0;
  for (size_t i = 0; i < rig.cameras.size(); ++i)
    for (size_t j = i + 1; j < rig.cameras.size(); ++j) {
      const Eigen::Vector3d b = rig.cameras[j].Center() - rig.cameras[i].Center();
      max_vertical = std::max(max_vertical, std::fabs(b.normalized().y()));
    }
  EXPECT_GT(max_vertical, 0.5);
}

TEST(RigPresets, FrontFacesTheFaceBackFacesTheBack) {
  for (const Camera& cam : MakeRig(RigPreset::kFront, 640, 480).cameras)
    EXPECT_GT(cam.Center().z(), 0.5) << cam.name;
  for (const Camera& cam : MakeRig(RigPreset::kBack, 640, 480).cameras)
    EXPECT_LT(cam.Center().z(), -0.5) << cam.name;
}

TEST(RigPresets, FocalLengthScalesWithWidth) {
  const Rig a = MakeRig(RigPreset::kFront, 640, 480);
  const Rig b = MakeRig(RigPreset::kFront, 160, 120);
  for (size_t c = 0; c < a.cameras.size(); ++c) {
    EXPECT_DOUBLE_EQ(a.cameras[c].fx, 4 * b.cameras[c].fx);
    EXPECT_EQ(b.cameras[c].width, 160);
    EXPECT_EQ(b.cameras[c].height, 120);
    EXPECT_TRUE(a.cameras[c].R.isApprox(b.cameras[c].R));
  }
}

TEST(RigPresets, RejectsBadImageSizes) {
  try {
    MakeRig(RigPreset::kFront, 8, 480);
    FAIL() << "no error";
  } catch (const OptionsError& e) {
    EXPECT_EQ(std::string(e.what()), "width: 8 is outside [16, 8192] pixels");
  }
  EXPECT_THROW(MakeRig(RigPreset::kFront, 640, 100000), OptionsError);
}

TEST(Checkerboard, CornersAndPosesFaceTheFrontRig) {
  const Checkerboard board;
  const std::vector<Eigen::Vector3d> corners = board.CornersInBoard();
  ASSERT_EQ(corners.size(), 54u);
  EXPECT_DOUBLE_EQ(corners[1].x(), 0.025);
  EXPECT_DOUBLE_EQ(corners[9].y(), 0.025);
  const Rig rig = MakeRig(RigPreset::kCheckerboard, 640, 480);
  for (int f = 0; f < 50; ++f) {
    const Eigen::Isometry3d pose = BoardPoseAt(board, f / 100.0);
    EXPECT_TRUE((pose.linear().transpose() * pose.linear()).isIdentity(1e-12));
    EXPECT_LT((pose * board.Centre()).norm(), 0.1);
    const Eigen::Vector3d printed_normal = pose.linear() * Eigen::Vector3d(0, 0, -1);
    EXPECT_GT(printed_normal.z(), 0.5) << "frame " << f;
    int visible = 0;
    for (const Eigen::Vector3d& c : corners) {
      const auto p = rig.cameras[0].Project(pose * c);
      if (p && rig.cameras[0].InImage(*p)) ++visible;
    }
    EXPECT_EQ(visible, 54) << "frame " << f;
  }
}

}  // namespace
}  // namespace hair4d::synth
