#include "temporal/temporal_metrics.h"

#include <gtest/gtest.h>

namespace hair4d {
namespace {

// Two straight strands of 3 points, 1 cm segments.
struct Strands {
  std::vector<Eigen::Vector3d> points;
  std::vector<std::vector<int>> lines = {{0, 1, 2}, {3, 4, 5}};
  explicit Strands(const Eigen::Vector3d& shift) {
    for (int s = 0; s < 2; ++s) {
      for (int j = 0; j < 3; ++j) points.push_back(Eigen::Vector3d(0.01 * j, 0.005 * s, 0.8) + shift);
    }
  }
};

TEST(SampleStrands, SamplesAreMaterialPointsFoundAgainInAnotherFrame) {
  const Strands a(Eigen::Vector3d::Zero());
  const Strands b(Eigen::Vector3d(0.001, -0.002, 0.003));
  const StrandSamples s = SampleStrands(a.points, a.lines, 0.5e-3);
  EXPECT_EQ(s.points.size(), 2u * 41u);  // 20 steps per segment, shared joints once
  const auto moved = LocateSamples(s.samples, b.points, b.lines);
  for (size_t i = 0; i < moved.size(); ++i) {
    EXPECT_NEAR((moved[i] - s.points[i] - Eigen::Vector3f(0.001f, -0.002f, 0.003f)).norm(), 0.0, 1e-6);
  }
}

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
