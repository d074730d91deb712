// Order statistics of samples: quantiles and medians for scores, summaries and robust
// estimates. Each picks one element (or the mean of two) by nth_element, so `values` is
// reordered; the result does not depend on its order.
#pragma once

#include <vector>

namespace hair4d {

// Which element is the q-quantile of n values, by rank r in [0, n) of the sorted values
// (numpy's method names).
enum class QuantileRule {
  kNearest,   // r = floor(q·(n − 1) + 0.5): the nearest rank, halves rounded up
  kLower,     // r = floor(q·(n − 1))
  kMidpoint,  // mean of ranks floor and ceil of q·(n − 1); for q = 0.5 the textbook
              // median (the mean of the two middle values when n is even)
};

// The q-quantile of `values`, q in [0, 1]; NaN for empty input. `values` is reordered.
// With kNearest, Quantile(values, 0.5) is the upper of the two middle values for even n.
double Quantile(std::vector<double>& values, double q, QuantileRule rule = QuantileRule::kNearest);
float Quantile(std::vector<float>& values, double q, QuantileRule rule = QuantileRule::kNearest);

}  // namespace hair4d
