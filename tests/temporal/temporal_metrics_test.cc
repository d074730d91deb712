#include "temporal/temporal_metrics.h"

#include <gtest/gtest.h>

namespace hair4d {
namespace {

TEST(MeanJitter, ZeroForLinearMotionAndTheSecondDifferenceOtherwise) {
  std::vector<std::vector<Eigen::Vector3f>> linear, bumpy;
  for (int t = 0; t < 5; ++t) {
    linear.push_back({Eigen::Vector3f(0.001f * t, 0, 0)});
    bumpy.push_back({Eigen::Vector3f(0, t % 2 == 0 ? 0.0f : 0.001f, 0)});
  }
  EXPECT_NEAR(MeanJitter(linear), 0.0, 1e-9);
  EXPECT_NEAR(MeanJitter(bumpy), 0.002, 1e-7);
}

TEST(ScoreDisplacement, ErrorIsTheDifferenceOfDisplacements) {
  const std::vector<Eigen::Vector3f> v0 = {{0, 0, 0.8f}}, v1 = {{0.004f, 0, 0.8f}};
  const std::vector<Eigen::Vector3f> g0 = {{0, 0.001f, 0.8f}}, g1 = {{0.005f, 0.001f, 0.8f}};
  const DisplacementScores s = ScoreDisplacement(v0, v1, g0, g1);
  EXPECT_NEAR(s.median_error_mm, 1.0, 1e-3);
  EXPECT_NEAR(s.median_true_motion_mm, 5.0, 1e-3);
  EXPECT_NEAR(s.median_match_distance_mm, 1.0, 1e-3);
}

}  // namespace
}  // namespace hair4d
