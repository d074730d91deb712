#include "core/strands/strand_tracing.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/util/error.h"

namespace hair4d {
namespace {

// A gently bent curve in the plane z = 0.5 m: x = x0 + a·sin(y / 0.02), y from 0 to len.
Eigen::Vector3f CurvePoint(float x0, float a, float y) {
  return {x0 + a * std::sin(y / 0.02f), y, 0.5f};
}
Eigen::Vector3f CurveTangent(float a, float y) {
  return Eigen::Vector3f(a / 0.02f * std::cos(y / 0.02f), 1.0f, 0.0f).normalized();
}

// Oriented points scattered around the curves (±0.2 mm across), one per 0.25 mm of length
// and lane, with a random tangent sign.
OrientedPoints CurvePoints(const std::vector<float>& x0s, float a, float length, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> jitter(-0.0002f, 0.0002f);
  std::bernoulli_distribution flip(0.5);
  OrientedPoints points;
  for (float x0 : x0s) {
    for (float y = 0; y <= length; y += 0.00025f) {
      for (int lane = 0; lane < 3; ++lane) {
        Eigen::Vector3f p = CurvePoint(x0, a, y) + Eigen::Vector3f(jitter(rng), 0, jitter(rng));
        points.positions.push_back(p);
        points.directions.push_back(flip(rng) ? -CurveTangent(a, y) : CurveTangent(a, y));
        points.confidence.push_back(0.5f);
        points.view.push_back(0);
      }
    }
  }
  return points;
}

double DistanceToCurve(const Eigen::Vector3f& p, float x0, float a) {
  double best = 1e9;
  for (float y = -0.01f; y <= 0.2f; y += 0.00005f) {
    best = std::min<double>(best, (CurvePoint(x0, a, y) - p).norm());
  }
  return best;
}

double Length(const std::vector<Eigen::Vector3f>& s) {
  double l = 0;
  for (size_t k = 1; k < s.size(); ++k) l += (s[k] - s[k - 1]).norm();
  return l;
}

TEST(StrandTracing, RecoversAFieldOfKnownCurves) {
  const std::vector<float> x0s = {0.0f, 0.006f, 0.012f};
  const float a = 0.003f, length = 0.05f;
  const OrientedPoints points = CurvePoints(x0s, a, length, 1);
  StrandTracingSummary summary;
  const auto strands = TraceStrands(points, StrandTracingOptions{}, &summary);
  ASSERT_GE(strands.size(), x0s.size());
  // Each curve has one strand along it of most of its length, within 0.3 mm of it.
  for (float x0 : x0s) {
    double longest = 0;
    for (const auto& s : strands) {
      double worst = 0;
      for (const auto& p : s) worst = std::max(worst, DistanceToCurve(p, x0, a));
      if (worst < 0.0003) longest = std::max(longest, Length(s));
    }
    EXPECT_GT(longest, 0.9 * length) << "curve at x0 = " << x0;
  }
  // Every strand lies on some curve and its points are 1 mm apart.
  for (const auto& s : strands) {
    for (const auto& p : s) {
      double d = 1e9;
      for (float x0 : x0s) d = std::min(d, DistanceToCurve(p, x0, a));
      EXPECT_LT(d, 0.0005);
    }
    for (size_t k = 1; k < s.size(); ++k) EXPECT_NEAR((s[k] - s[k - 1]).norm(), 0.001, 2e-4);
  }
  EXPECT_EQ(summary.strands, static_cast<int>(strands.size()));
}

TEST(StrandTracing, SameResultTwice) {
  const OrientedPoints points = CurvePoints({0.0f, 0.005f}, 0.002f, 0.03f, 2);
  EXPECT_EQ(TraceStrands(points, {}), TraceStrands(points, {}));
}

TEST(StrandTracing, CoveredHairGetsNoNewStrands) {
  const OrientedPoints points = CurvePoints({0.0f}, 0.0f, 0.03f, 3);
  std::vector<Eigen::Vector3f> covered, directions;
  for (float y = 0; y <= 0.03f; y += 0.0005f) {
    covered.push_back(CurvePoint(0, 0, y));
    directions.push_back(Eigen::Vector3f::UnitY());
  }
  EXPECT_TRUE(TraceStrands(points, {}, nullptr, covered, directions).empty());
  // The same points covered by a strand running across them do not count.
  for (auto& d : directions) d = Eigen::Vector3f::UnitX();
  EXPECT_FALSE(TraceStrands(points, {}, nullptr, covered, directions).empty());
}

TEST(StrandTracing, NoPointsNoStrands) { EXPECT_TRUE(TraceStrands(OrientedPoints{}, {}).empty()); }

std::vector<Eigen::Vector3f> Segment(const Eigen::Vector3f& a, const Eigen::Vector3f& b, int n) {
  std::vector<Eigen::Vector3f> out;
  for (int k = 0; k <= n; ++k) out.push_back(a + (b - a) * (static_cast<float>(k) / n));
  return out;
}

TEST(StrandLinking, JoinsTwoHalvesOfOneCurveWhicheverWayTheyRun) {
  StrandTracingOptions options;
  options.link_max_gap_m = 0.003;
  options.link_max_angle_deg = 30;
  const auto first = Segment({0, 0, 0.5f}, {0, 0.01f, 0.5f}, 10);
  auto second = Segment({0, 0.012f, 0.5f}, {0.001f, 0.022f, 0.5f}, 10);
  std::reverse(second.begin(), second.end());  // runs the other way
  int links = 0;
  const auto linked = LinkStrands({first, second}, options, &links);
  ASSERT_EQ(linked.size(), 1u);
  EXPECT_EQ(links, 1);
  EXPECT_EQ(linked[0].size(), 22u);
  EXPECT_NEAR(Length(linked[0]), 0.01 + 0.002 + (second.front() - second.back()).norm(), 1e-5);
}

TEST(StrandLinking, DoesNotJoinCrossingCurvesOrFarEnds) {
  StrandTracingOptions options;
  options.link_max_gap_m = 0.003;
  options.link_max_angle_deg = 30;
  // Ends 2 mm apart but at right angles.
  const auto a = Segment({0, 0, 0.5f}, {0, 0.01f, 0.5f}, 10);
  const auto b = Segment({0.002f, 0.012f, 0.5f}, {0.012f, 0.012f, 0.5f}, 10);
  EXPECT_EQ(LinkStrands({a, b}, options).size(), 2u);
  // In line but 5 mm apart.
  const auto c = Segment({0, 0.015f, 0.5f}, {0, 0.025f, 0.5f}, 10);
  EXPECT_EQ(LinkStrands({a, c}, options).size(), 2u);
  // Side by side, parallel (ends face the same way): not a continuation.
  const auto d = Segment({0.001f, 0, 0.5f}, {0.001f, 0.01f, 0.5f}, 10);
  EXPECT_EQ(LinkStrands({a, d}, options).size(), 2u);
}

TEST(StrandLinking, ThreePiecesMakeOneChainNotALoop) {
  StrandTracingOptions options;
  const auto a = Segment({0, 0, 0.5f}, {0, 0.01f, 0.5f}, 10);
  const auto b = Segment({0, 0.011f, 0.5f}, {0, 0.02f, 0.5f}, 9);
  const auto c = Segment({0, 0.021f, 0.5f}, {0, 0.03f, 0.5f}, 9);
  int links = 0;
  const auto linked = LinkStrands({c, a, b}, options, &links);
  ASSERT_EQ(linked.size(), 1u);
  EXPECT_EQ(links, 2);
  EXPECT_EQ(linked[0].size(), a.size() + b.size() + c.size());
}

TEST(StrandTracing, ResampleKeepsEndsAndSpacing) {
  const auto line = Segment({0, 0, 0}, {0.0107f, 0, 0}, 3);
  const auto r = ResamplePolyline(line, 0.001);
  EXPECT_EQ(r.front(), line.front());
  EXPECT_EQ(r.back(), line.back());
  ASSERT_EQ(r.size(), 12u);  // round(10.7) = 11 segments
  for (size_t k = 1; k < r.size(); ++k) EXPECT_NEAR((r[k] - r[k - 1]).norm(), 0.0107 / 11, 1e-6);
}

TEST(StrandTracing, BadOptionsNameTheField) {
  StrandTracingOptions options;
  options.support_radius_m = 0;
  try {
    TraceStrands(OrientedPoints{}, options);
    FAIL();
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find("StrandTracingOptions.support_radius_m"),
              std::string::npos);
  }
}

}  // namespace
}  // namespace hair4d
