#include "core/util/statistics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace hair4d {
namespace {

// 100, 99, ..., 0: the value of rank r is r.
std::vector<double> Countdown() {
  std::vector<double> v;
  for (int i = 0; i <= 100; ++i) v.push_back(100 - i);
  return v;
}

TEST(Quantile, MedianAndP90OfKnownValues) {
  std::vector<double> v = Countdown();
  EXPECT_DOUBLE_EQ(Quantile(v, 0.5), 50.0);
  EXPECT_DOUBLE_EQ(Quantile(v, 0.9), 90.0);
  std::vector<float> f = {3.0f, 1.0f, 2.0f};
  EXPECT_FLOAT_EQ(Quantile(f, 0.5), 2.0f);
}

TEST(Quantile, ZeroAndOneAreTheExtremes) {
  for (const QuantileRule rule :
       {QuantileRule::kNearest, QuantileRule::kLower, QuantileRule::kMidpoint}) {
    std::vector<double> v = {4.0, -2.0, 7.5, 0.0};
    EXPECT_DOUBLE_EQ(Quantile(v, 0.0, rule), -2.0);
    EXPECT_DOUBLE_EQ(Quantile(v, 1.0, rule), 7.5);
    std::vector<double> one = {3.0};
    EXPECT_DOUBLE_EQ(Quantile(one, 0.5, rule), 3.0);
  }
}

TEST(Quantile, EmptyInputIsNaN) {
  for (const QuantileRule rule :
       {QuantileRule::kNearest, QuantileRule::kLower, QuantileRule::kMidpoint}) {
    std::vector<double> empty;
    EXPECT_TRUE(std::isnan(Quantile(empty, 0.5, rule)));
    std::vector<float> empty_f;
    EXPECT_TRUE(std::isnan(Quantile(empty_f, 0.5, rule)));
  }
}

TEST(Quantile, RulesPickTheirRanks) {
  // Ranks 0..3 hold 10, 20, 30, 40; q (n - 1) = 1.5 for q = 0.5, 0.3 for q = 0.1.
  std::vector<double> v = {40, 10, 30, 20};
  EXPECT_DOUBLE_EQ(Quantile(v, 0.5), 30.0);  // nearest: halves round up
  EXPECT_DOUBLE_EQ(Quantile(v, 0.5, QuantileRule::kLower), 20.0);
  EXPECT_DOUBLE_EQ(Quantile(v, 0.5, QuantileRule::kMidpoint), 25.0);
  EXPECT_DOUBLE_EQ(Quantile(v, 0.1), 10.0);
  EXPECT_DOUBLE_EQ(Quantile(v, 0.1, QuantileRule::kMidpoint), 15.0);
  std::vector<double> odd = {5, 1, 3};
  EXPECT_DOUBLE_EQ(Quantile(odd, 0.5, QuantileRule::kMidpoint), 3.0);
  std::vector<double> c = Countdown();
  EXPECT_DOUBLE_EQ(Quantile(c, 0.125, QuantileRule::kLower), 12.0);  // rank 12.5
  EXPECT_DOUBLE_EQ(Quantile(c, 0.125), 13.0);
}

// The element is the one the sorted values hold at the rule's rank, whatever the order.
TEST(Quantile, MatchesSortedValuesAtTheRank) {
  std::mt19937 rng(17);
  std::uniform_int_distribution<int> value(0, 20);  // with ties
  for (int n = 1; n <= 40; ++n) {
    std::vector<double> v(n);
    for (double& x : v) x = value(rng);
    std::vector<double> sorted = v;
    std::sort(sorted.begin(), sorted.end());
    for (const double q : {0.0, 0.1, 0.5, 0.9, 0.95, 1.0}) {
      const double position = q * (n - 1);
      std::vector<double> a = v, b = v, c = v;
      EXPECT_EQ(Quantile(a, q), sorted[static_cast<size_t>(std::floor(position + 0.5))]);
      EXPECT_EQ(Quantile(b, q, QuantileRule::kLower),
                sorted[static_cast<size_t>(std::floor(position))]);
      EXPECT_EQ(Quantile(c, q, QuantileRule::kMidpoint),
                0.5 * (sorted[static_cast<size_t>(std::floor(position))] +
                       sorted[static_cast<size_t>(std::ceil(position))]));
    }
  }
}

}  // namespace
}  // namespace hair4d
