#include "data/synth/hair_model.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/util/error.h"

namespace hair4d::synth {
namespace {

constexpr int kStrands = 1500;
constexpr double kLengthTolerance = 0.25;  // waves lengthen, clumping shortens the rest path

HairOptions SmallHair(HairPreset preset = HairPreset::kWavy) {
  HairOptions o;
  o.preset = preset;
  o.strand_count = kStrands;
  o.seed = 7;
  return o;
}

double StrandLength(const HairModel& m, int i) {
  double len = 0;
  for (int k = m.offsets[i]; k + 1 < m.offsets[i + 1]; ++k)
    len += (m.rest_points[k + 1] - m.rest_points[k]).norm();
  return len;
}

TEST(HairModel, HasRequestedStrandsAndPoints) {
  for (HairPreset preset : {HairPreset::kStraight, HairPreset::kWavy, HairPreset::kCurly}) {
    const HairOptions o = SmallHair(preset);
    const HairModel m = GenerateHair(o);
    ASSERT_EQ(m.StrandCount(), kStrands);
    EXPECT_EQ(m.PointCount(), kStrands * o.PointsPerStrand());
    EXPECT_GE(o.PointsPerStrand(), 24);
    EXPECT_LE(o.PointsPerStrand(), 40);
    EXPECT_EQ(static_cast<int>(m.strand_albedo.size()), kStrands);
    EXPECT_EQ(static_cast<int>(m.clump_of_strand.size()), kStrands);
  }
}

TEST(HairModel, RootsOnScalpAndPointsOutsideHead) {
  const HairModel m = GenerateHair(SmallHair());
  for (int i = 0; i < m.StrandCount(); ++i) {
    const Eigen::Vector3d root = m.rest_points[m.offsets[i]];
    EXPECT_LT(std::fabs(m.head.ApproxDistance(root)), 1e-3) << "strand " << i;
    EXPECT_TRUE(OnScalp(root.cwiseQuotient(m.head.semi_axes_m).normalized())) << "strand " << i;
    for (int k = m.offsets[i] + 1; k < m.offsets[i + 1]; ++k)
      ASSERT_FALSE(m.head.Contains(m.rest_points[k])) << "strand " << i << " point " << k;
  }
}

TEST(HairModel, LengthsWithinPresetRange) {
  const HairOptions o = SmallHair();
  const HairModel m = GenerateHair(o);
  for (int i = 0; i < m.StrandCount(); ++i) {
    const double len = StrandLength(m, i);
    EXPECT_GE(len, o.MinLength() * (1 - kLengthTolerance)) << "strand " << i;
    EXPECT_LE(len, o.MaxLength() * (1 + kLengthTolerance)) << "strand " << i;
  }
  EXPECT_GE(o.MinLength(), 0.15 - 1e-12);
  EXPECT_LE(o.MaxLength(), 0.30 + 1e-12);
}

// Over the top of the head the hair is a layer a few mm to ~2 cm thick.
TEST(HairModel, FormsThinLayerOverScalpAndFallsDownTheBack) {
  constexpr double kMaxLayer_m = 0.025;
  const HairModel m = GenerateHair(SmallHair());
  int top_points = 0, thick_points = 0, low_back_points = 0;
  for (const Eigen::Vector3d& p : m.rest_points) {
    if (p.y() > 0.06) {
      ++top_points;
      if (m.head.ApproxDistance(p) > kMaxLayer_m) ++thick_points;
    }
    if (p.y() < -0.1 && p.z() < 0.0) ++low_back_points;
  }
  ASSERT_GT(top_points, 1000);
  EXPECT_LT(thick_points, top_points / 50) << thick_points << " of " << top_points;
  EXPECT_GT(low_back_points, m.PointCount() / 10);
}

TEST(HairModel, FollowersApproachTheirGuideTowardTips) {
  const HairModel m = GenerateHair(SmallHair());
  double root_gap = 0, tip_gap = 0;
  int n = 0;
  for (int i = 0; i < m.StrandCount(); ++i) {
    const int g = m.guide_of_clump[m.clump_of_strand[i]];
    if (g == i) continue;
    const int last = m.StrandSize(i) - 1;
    // Compare with the gap the roots have, scaled along the strand.
    root_gap += (m.rest_points[m.offsets[i]] - m.rest_points[m.offsets[g]]).norm();
    tip_gap += (m.rest_points[m.offsets[i] + last] - m.rest_points[m.offsets[g] + last]).norm();
    ++n;
  }
  ASSERT_GT(n, 0);
  EXPECT_LT(tip_gap / n, 1.5 * root_gap / n);
}

TEST(HairModel, SameSeedSameHairDifferentSeedDifferentHair) {
  const HairModel a = GenerateHair(SmallHair());
  const HairModel b = GenerateHair(SmallHair());
  HairOptions other = SmallHair();
  other.seed = 8;
  const HairModel c = GenerateHair(other);
  ASSERT_EQ(a.rest_points.size(), b.rest_points.size());
  EXPECT_TRUE(std::equal(a.rest_points.begin(), a.rest_points.end(), b.rest_points.begin()));
  EXPECT_FALSE(std::equal(a.rest_points.begin(), a.rest_points.end(), c.rest_points.begin()));
}

TEST(HairOptions, ValidateNamesFieldValueAndRule) {
  auto message = [](const HairOptions& o) {
    try {
      o.Validate();
    } catch (const OptionsError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  HairOptions o;
  o.strand_count = 50;
  EXPECT_EQ(message(o), "HairOptions.strand_count: 50 is outside [100, 30000]");
  o = HairOptions();
  o.points_per_strand = 4;
  EXPECT_EQ(message(o), "HairOptions.points_per_strand: 4 is outside [8, 64] (0 = preset default)");
  o = HairOptions();
  o.min_length_m = 0.3;
  o.max_length_m = 0.2;
  EXPECT_EQ(message(o), "HairOptions.min_length_m: 0.3 is larger than max_length_m 0.2");
  o = HairOptions();
  o.clump_strength = 1.5;
  EXPECT_EQ(message(o), "HairOptions.clump_strength: 1.5 is outside [0, 1]");
  o = HairOptions();
  o.layer_thickness_m = 0.5;
  EXPECT_EQ(message(o), "HairOptions.layer_thickness_m: 0.5 is outside [0.002, 0.03] m");
  o = HairOptions();
  o.strands_per_clump = 0;
  EXPECT_EQ(message(o), "HairOptions.strands_per_clump: 0 is outside [1, 500]");
  EXPECT_THROW(GenerateHair(o), OptionsError);
}

}  // namespace
}  // namespace hair4d::synth
