#include "core/eval/head_pose_eval.h"

#include <gtest/gtest.h>

#include <cmath>

namespace hair4d {
namespace {

constexpr double kTolerance_deg = 1e-9;
constexpr double kTolerance_mm = 1e-9;
constexpr double kExtraRotation_deg = 2.0;
constexpr int kFrames = 20;

Eigen::Isometry3d Pose(const Eigen::Vector3d& rotation_vector, const Eigen::Vector3d& t) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  const double angle = rotation_vector.norm();
  if (angle > 0) pose.linear() = Eigen::AngleAxisd(angle, rotation_vector / angle).matrix();
  pose.translation() = t;
  return pose;
}

// A head turning and nodding about a neck pivot, drifting forward.
Eigen::Isometry3d Truth(int f) {
  const double s = 0.05 * f;
  const Eigen::Isometry3d rotation =
      Pose(Eigen::Vector3d(0.3 * s, 0.8 * std::sin(s), 0.1 * s), Eigen::Vector3d::Zero());
  const Eigen::Vector3d pivot(0.0, -0.09, -0.01);
  Eigen::Isometry3d pose = Eigen::Translation3d(pivot) * rotation * Eigen::Translation3d(-pivot);
  pose.translation() += Eigen::Vector3d(0.001 * f, 0.0, 0.002 * f);
  return pose;
}

// The tracker's head frame: another origin and axes than the synthetic head's.
const Eigen::Isometry3d kFrameChange =
    Pose(Eigen::Vector3d(0.4, -0.2, 1.1), Eigen::Vector3d(0.01, 0.03, -0.02));

std::vector<HeadPoseSample> Samples() {
  std::vector<HeadPoseSample> samples;
  for (int f = 0; f < kFrames; ++f) samples.push_back({f, Truth(f), Truth(f) * kFrameChange});
  return samples;
}

TEST(HeadPoseEval, AnotherHeadFrameScoresZero) {
  const HeadPoseScores s = ScoreHeadPoses(Samples());
  ASSERT_EQ(s.frames.size(), static_cast<size_t>(kFrames));
  EXPECT_EQ(s.reference_frame, 0);
  EXPECT_EQ(s.frames_with_pose, kFrames);
  EXPECT_EQ(s.frames_without_pose, 0);
  EXPECT_LT(s.rotation_error_max_deg, kTolerance_deg);
  EXPECT_LT(s.position_error_max_mm, kTolerance_mm);
  EXPECT_GT(s.true_rotation_median_deg, 10.0) << "the truth should move";
}

TEST(HeadPoseEval, ExtraRotationAboutTheHeadCentreIsItsAngle) {
  std::vector<HeadPoseSample> samples = Samples();
  // From frame 5 on, the estimate is turned 2 degrees more about the true head centre
  // (world axis): the rotation error is 2 degrees and the head centre does not move.
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, 3).normalized();
  for (int f = 5; f < kFrames; ++f) {
    const Eigen::Vector3d centre = Truth(f).translation();
    const Eigen::Isometry3d turn =
        Eigen::Translation3d(centre) *
        Pose(axis * kExtraRotation_deg * M_PI / 180.0, Eigen::Vector3d::Zero()) *
        Eigen::Translation3d(-centre);
    samples[f].estimate = turn * *samples[f].estimate;
  }
  const HeadPoseScores s = ScoreHeadPoses(samples);
  for (const HeadPoseFrameError& e : s.frames) {
    EXPECT_NEAR(e.rotation_error_deg, e.frame >= 5 ? kExtraRotation_deg : 0.0, kTolerance_deg)
        << "frame " << e.frame;
    EXPECT_LT(e.position_error_mm, kTolerance_mm) << "frame " << e.frame;
  }
  EXPECT_NEAR(s.rotation_error_max_deg, kExtraRotation_deg, kTolerance_deg);
  EXPECT_NEAR(s.rotation_error_median_deg, kExtraRotation_deg, kTolerance_deg);
}

TEST(HeadPoseEval, OffsetIsThePositionErrorAndTheFirstPoseIsTheReference) {
  std::vector<HeadPoseSample> samples = Samples();
  samples[0].estimate.reset();
  samples[1].estimate.reset();
  samples[7].estimate.reset();
  const Eigen::Vector3d offset(0.003, -0.004, 0.0);  // 5 mm
  for (int f = 10; f < kFrames; ++f) samples[f].estimate->translation() += offset;
  const HeadPoseScores s = ScoreHeadPoses(samples);
  EXPECT_EQ(s.reference_frame, 2);
  EXPECT_EQ(s.frames_with_pose, kFrames - 3);
  EXPECT_EQ(s.frames_without_pose, 3);
  ASSERT_EQ(s.frames.size(), static_cast<size_t>(kFrames - 3));
  for (const HeadPoseFrameError& e : s.frames) {
    EXPECT_NEAR(e.position_error_mm, e.frame >= 10 ? 5.0 : 0.0, 1e-6) << "frame " << e.frame;
    EXPECT_LT(e.rotation_error_deg, kTolerance_deg);
  }
  EXPECT_NEAR(s.position_error_max_mm, 5.0, 1e-6);
  EXPECT_NEAR(s.position_error_p90_mm, 5.0, 1e-6);
}

TEST(HeadPoseEval, NoEstimateGivesNoFigures) {
  std::vector<HeadPoseSample> samples = Samples();
  for (HeadPoseSample& s : samples) s.estimate.reset();
  const HeadPoseScores s = ScoreHeadPoses(samples);
  EXPECT_FALSE(s.reference_frame.has_value());
  EXPECT_EQ(s.frames_without_pose, kFrames);
  EXPECT_TRUE(std::isnan(s.rotation_error_median_deg));
  EXPECT_TRUE(std::isnan(s.position_error_max_mm));
}

TEST(HeadPoseEval, RotationAngleIsAccurateAtSmallAndLargeAngles) {
  for (double deg : {1e-6, 0.01, 2.0, 90.0, 179.0}) {
    const Eigen::Matrix3d r =
        Eigen::AngleAxisd(deg * M_PI / 180.0, Eigen::Vector3d(0, 0.6, 0.8)).matrix();
    EXPECT_NEAR(RotationAngleDeg(r), deg, 1e-9 * std::max(1.0, deg));
  }
}

}  // namespace
}  // namespace hair4d
