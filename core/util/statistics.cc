#include "core/util/statistics.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstddef>
#include <limits>

namespace hair4d {
namespace {

template <typename T>
T QuantileOf(std::vector<T>& values, double q, QuantileRule rule) {
  assert(q >= 0.0 && q <= 1.0);
  if (values.empty()) return std::numeric_limits<T>::quiet_NaN();
  const size_t n = values.size();
  const double position = q * (n - 1);
  const auto select = [&](size_t rank) {
    std::nth_element(values.begin(), values.begin() + rank, values.end());
    return values[rank];
  };
  switch (rule) {
    case QuantileRule::kNearest:
      return select(std::min(n - 1, static_cast<size_t>(std::floor(position + 0.5))));
    case QuantileRule::kLower:
      return select(std::min(n - 1, static_cast<size_t>(std::floor(position))));
    case QuantileRule::kMidpoint: {
      const size_t lower = std::min(n - 1, static_cast<size_t>(std::floor(position)));
      const size_t upper = std::min(n - 1, static_cast<size_t>(std::ceil(position)));
      const T high = select(upper);
      if (lower == upper) return high;
      // nth_element left every value of rank < upper before it: their largest is rank lower.
      const T low = *std::max_element(values.begin(), values.begin() + upper);
      return static_cast<T>(0.5) * (high + low);
    }
  }
  assert(false);
  return std::numeric_limits<T>::quiet_NaN();
}

}  // namespace

double Quantile(std::vector<double>& values, double q, QuantileRule rule) {
  return QuantileOf(values, q, rule);
}

float Quantile(std::vector<float>& values, double q, QuantileRule rule) {
  return QuantileOf(values, q, rule);
}

}  // namespace hair4d
