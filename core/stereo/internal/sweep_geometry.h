// Helpers shared by the plane-sweep data terms (orientation_cost.cc,
// ncc_cost.cc): the projection of reference rays into another view as a
// function of inverse depth, and the best-views-kept average. Not a public API.
//
// A reference pixel p with undistorted normalised coordinates n = (n_x, n_y)
// at depth z (along the reference optical axis) is the world point
// C_r + z·R_rᵀ(n_x, n_y, 1). In camera j it is R_j C_r + t_j + z·R_j R_rᵀ(n, 1),
// proportional to u·origin_j + direction_j(p) with u = 1/z: two 3-vectors per
// (view, pixel), one multiply-add per label.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "core/geometry/camera.h"

namespace hair4d::internal {

struct SweepView {
  const Camera* camera = nullptr;
  Eigen::Vector3d origin;    // R_j C_r + t_j: the reference centre in camera j
  Eigen::Matrix3d rotation;  // R_j R_rᵀ: reference camera frame to camera j
  bool has_distortion = false;

  SweepView(const Camera& reference, const Camera& view)
      : camera(&view),
        origin(view.R * reference.Center() + view.t),
        rotation(view.R * reference.R.transpose()),
        has_distortion(view.HasDistortion()) {}

  // Pixel of the camera-frame point (hx, hy, hz); false when hz <= 0.
  bool Project(double hx, double hy, double hz, double* px, double* py) const {
    if (hz <= 1e-12) return false;
    double x = hx / hz, y = hy / hz;
    if (has_distortion) {
      const auto& d = camera->distortion;
      const double r2 = x * x + y * y;
      const double radial = 1 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
      const double xd = x * radial + 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x);
      const double yd = y * radial + d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y;
      x = xd;
      y = yd;
    }
    *px = camera->fx * x + camera->cx;
    *py = camera->fy * y + camera->cy;
    return true;
  }
};

// Mean of the `keep` lowest costs weighted by their weights: Σ w c / Σ w over
// the kept views (unweighted when their weights are all zero). Reorders the arrays (n is small: the
// adjacent views).
inline float BestViewsMean(float* cost, float* weight, int n, int keep) {
  for (int i = 1; i < n; ++i) {  // insertion sort by cost
    const float c = cost[i], w = weight[i];
    int k = i - 1;
    while (k >= 0 && cost[k] > c) {
      cost[k + 1] = cost[k];
      weight[k + 1] = weight[k];
      --k;
    }
    cost[k + 1] = c;
    weight[k + 1] = w;
  }
  const int kept = std::min(keep, n);
  float sum = 0, sum_w = 0, plain = 0;
  for (int i = 0; i < kept; ++i) {
    sum += weight[i] * cost[i];
    sum_w += weight[i];
    plain += cost[i];
  }
  return sum_w > 0 ? sum / sum_w : plain / kept;  // all weights zero: unweighted
}

// Nearest-pixel index of a continuous coordinate (pixel centres at integers).
inline int NearestPixel(double v) { return static_cast<int>(std::floor(v + 0.5)); }

}  // namespace hair4d::internal
