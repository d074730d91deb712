#include "core/eval/strand_distance.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace hair4d {
namespace {

// Two straight strands of 3 points, 1 cm segments, 5 mm apart.
struct Strands {
  std::vector<Eigen::Vector3d> points;
  std::vector<std::vector<int>> lines = {{0, 1, 2}, {3, 4, 5}};
  explicit Strands(const Eigen::Vector3d& shift) {
    for (int s = 0; s < 2; ++s) {
      for (int j = 0; j < 3; ++j)
        points.push_back(Eigen::Vector3d(0.01 * j, 0.005 * s, 0.8) + shift);
    }
  }
};

TEST(SampleStrands, SpacingBoundAndMaterialPointsFoundAgainInAnotherFrame) {
  const Strands a(Eigen::Vector3d::Zero());
  const Strands b(Eigen::Vector3d(0.001, -0.002, 0.003));
  const StrandSamples s = SampleStrands(a.points, a.lines, 0.5e-3);
  EXPECT_EQ(s.points.size(), 2u * 41u);  // 20 steps per segment, the joint once
  for (size_t i = 1; i < s.points.size(); ++i) {
    if (s.samples[i].line != s.samples[i - 1].line) continue;
    EXPECT_LE((s.points[i] - s.points[i - 1]).norm(), 0.5e-3 + 1e-7);
  }
  const auto moved = LocateSamples(s.samples, b.points, b.lines);
  for (size_t i = 0; i < moved.size(); ++i) {
    EXPECT_NEAR((moved[i] - s.points[i] - Eigen::Vector3f(0.001f, -0.002f, 0.003f)).norm(), 0.0,
                1e-6);
  }
}

TEST(StrandDistance, IsTheExactDistanceToThePolylineNotToTheSamples) {
  const Strands a(Eigen::Vector3d::Zero());
  // Coarse samples (4 mm) on purpose: the answer must still be exact.
  const StrandDistance distance(a.points, a.lines, 4e-3);
  const std::vector<Eigen::Vector3f> queries = {
      {0.0051f, 0.0f, 0.8003f},  // 0.3 mm above strand 0 between samples
      {0.0151f, 0.0049f, 0.8f},  // 0.1 mm off strand 1
      {0.025f, 0.0f, 0.8f}};     // 5 mm beyond the end of strand 0
  const auto d = distance.Distance(queries);
  EXPECT_NEAR(d[0], 0.3e-3, 1e-7);
  EXPECT_NEAR(d[1], 0.1e-3, 1e-7);
  EXPECT_NEAR(d[2], 5e-3, 1e-7);
}

TEST(StrandDistance, NearestGivesTheDistanceAndTheNearestSegmentsTangent) {
  // An L: 1 cm along +x, then 1 cm along +y; and one straight strand along +z far away.
  const std::vector<Eigen::Vector3d> points = {
      {0, 0, 0.8}, {0.01, 0, 0.8}, {0.01, 0.01, 0.8}, {0.1, 0, 0.8}, {0.1, 0, 0.81}};
  const StrandDistance distance(points, {{0, 1, 2}, {3, 4}}, 4e-3);
  const std::vector<Eigen::Vector3f> queries = {
      {0.004f, 0.0003f, 0.8f},   // 0.3 mm beside the x leg
      {0.0102f, 0.006f, 0.8f},   // 0.2 mm beside the y leg
      {0.1001f, 0.0f, 0.805f}};  // 0.1 mm beside the z strand
  const std::vector<StrandHit> hits = distance.Nearest(queries);
  const std::vector<double> d = distance.Distance(queries);
  ASSERT_EQ(hits.size(), 3u);
  EXPECT_NEAR(hits[0].distance_m, 0.3e-3, 1e-7);
  EXPECT_NEAR(hits[1].distance_m, 0.2e-3, 1e-7);
  EXPECT_NEAR(hits[2].distance_m, 0.1e-3, 1e-7);
  EXPECT_NEAR((hits[0].tangent - Eigen::Vector3f::UnitX()).norm(), 0.0, 1e-6);
  EXPECT_NEAR((hits[1].tangent - Eigen::Vector3f::UnitY()).norm(), 0.0, 1e-6);
  EXPECT_NEAR((hits[2].tangent - Eigen::Vector3f::UnitZ()).norm(), 0.0, 1e-6);
  for (size_t q = 0; q < queries.size(); ++q) EXPECT_EQ(d[q], hits[q].distance_m);
}

TEST(StrandDistance, NearestWithoutStrandsIsInfiniteWithoutTangent) {
  const StrandDistance distance({}, {}, 0.5e-3);
  const std::vector<StrandHit> hits = distance.Nearest({{0.0f, 0.0f, 0.8f}});
  ASSERT_EQ(hits.size(), 1u);
  EXPECT_TRUE(std::isinf(hits[0].distance_m));
  EXPECT_TRUE(hits[0].tangent.isZero());
}

TEST(StrandDistance, MatchesBruteForceOnRandomCurves) {
  std::mt19937 rng(11);
  std::normal_distribution<double> step(0.0, 0.002);
  std::uniform_real_distribution<double> where(-0.01, 0.01);
  std::vector<Eigen::Vector3d> points;
  std::vector<std::vector<int>> lines;
  for (int l = 0; l < 30; ++l) {
    Eigen::Vector3d p(where(rng), where(rng), 0.8 + where(rng));
    lines.emplace_back();
    for (int j = 0; j < 10; ++j) {
      lines.back().push_back(static_cast<int>(points.size()));
      points.push_back(p);
      p += Eigen::Vector3d(step(rng), step(rng), step(rng));
    }
  }
  const StrandDistance distance(points, lines, 0.5e-3);
  std::vector<Eigen::Vector3f> queries;
  for (int q = 0; q < 200; ++q)
    queries.push_back(Eigen::Vector3f(where(rng), where(rng), 0.8 + where(rng)));
  const auto d = distance.Distance(queries);
  for (size_t q = 0; q < queries.size(); ++q) {
    double best = 1e9;
    const Eigen::Vector3d p = queries[q].cast<double>();
    for (const auto& line : lines) {
      for (size_t s = 0; s + 1 < line.size(); ++s) {
        const Eigen::Vector3d a = points[line[s]], ab = points[line[s + 1]] - a;
        const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
        best = std::min(best, (p - a - t * ab).norm());
      }
    }
    EXPECT_LE(d[q], best + 0.25e-3 + 1e-9);  // the documented bound
    EXPECT_GE(d[q], best - 1e-9);
  }
}

}  // namespace
}  // namespace hair4d
