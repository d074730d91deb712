// Depth labels uniform in inverse depth (ALGORITHM.md §2): u_k = 1/z_k for
// k = 0..count-1, from u_0 = 1/z_min (nearest) to u_{count-1} = 1/z_max.
// Fractional labels (after sub-pixel refinement) map to depth the same way.
#pragma once

#include <cassert>

namespace hair4d {

struct DepthLabels {
  double depth_min_m = 0.5;
  double depth_max_m = 1.5;
  int count = 64;

  double InverseDepthStep() const {
    return count > 1 ? (1.0 / depth_min_m - 1.0 / depth_max_m) / (count - 1) : 0.0;
  }
  // Depth (z, metres) of a possibly fractional label.
  double Depth(double label) const {
    assert(count >= 1);
    return 1.0 / (1.0 / depth_min_m - label * InverseDepthStep());
  }
  // Fractional label of a depth (may fall outside [0, count-1]).
  double Label(double depth_m) const {
    const double step = InverseDepthStep();
    return step > 0 ? (1.0 / depth_min_m - 1.0 / depth_m) / step : 0.0;
  }
};

}  // namespace hair4d
