#include "temporal/depth_samples.h"

#include <cmath>

#include "core/util/error.h"

namespace hair4d {

void DepthSampleOptions::Validate() const {
  if (stride_px < 1 || stride_px > 16) {
    throw OptionsError("DepthSampleOptions.stride_px",
                       std::to_string(stride_px) + " must be in [1, 16]");
  }
  if (!(max_relative_jump > 0)) {
    throw OptionsError("DepthSampleOptions.max_relative_jump",
                       std::to_string(max_relative_jump) + " must be > 0");
  }
}

SurfaceSamples SampleDepthMap(const DepthMap& depth, const DepthSampleOptions& options) {
  options.Validate();
  SurfaceSamples samples;
  const cv::Mat& z = depth.depth_m;
  auto valid = [&](int x, int y) {
    if (x < 0 || y < 0 || x >= z.cols || y >= z.rows) return false;
    const float d = z.at<float>(y, x);
    return std::isfinite(d) && d > 0;
  };
  const Eigen::Vector3d centre = depth.camera.Center();
  for (int y = 0; y < z.rows; y += options.stride_px) {
    for (int x = 0; x < z.cols; x += options.stride_px) {
      if (!valid(x, y)) continue;
      const double d = z.at<float>(y, x);
      const int xs[2] = {x - 1, x + 1}, ys[2] = {y - 1, y + 1};
      bool ok = true;
      for (int i = 0; i < 2 && ok; ++i) {
        ok = valid(xs[i], y) && valid(x, ys[i]) &&
             std::abs(z.at<float>(y, xs[i]) - d) <= options.max_relative_jump * d &&
             std::abs(z.at<float>(ys[i], x) - d) <= options.max_relative_jump * d;
      }
      if (!ok) continue;
      auto point = [&](int u, int v) {
        return depth.camera.BackProject(Eigen::Vector2d(u, v), z.at<float>(v, u));
      };
      const Eigen::Vector3d p = point(x, y);
      Eigen::Vector3d n =
          (point(x + 1, y) - point(x - 1, y)).cross(point(x, y + 1) - point(x, y - 1));
      if (n.norm() <= 0) continue;
      n.normalize();
      if (n.dot(centre - p) < 0) n = -n;
      samples.points.push_back(p);
      samples.normals.push_back(n);
    }
  }
  return samples;
}

}  // namespace hair4d
