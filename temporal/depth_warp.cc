#include "temporal/depth_warp.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>
#include <sstream>
#include <string>

#include "core/util/error.h"

namespace hair4d {
namespace {

void Require(bool ok, const std::string& field, double value, const std::string& rule) {
  RequireOption(ok, "DepthWarpOptions", field, value, rule);
}

cv::Mat Grey(const cv::Mat& image) {
  if (image.type() == CV_8U) return image;
  if (image.type() != CV_8UC3) throw MismatchError("depth warp", "images must be CV_8UC3 or CV_8U");
  cv::Mat grey;
  cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  return grey;
}

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

}  // namespace

void DepthWarpOptions::Validate() const {
  Require(fill_iterations >= 0 && fill_iterations <= 64, "fill_iterations", fill_iterations,
          "must be in [0, 64]");
  Require(flow_pyramid_scale > 0 && flow_pyramid_scale < 1, "flow_pyramid_scale",
          flow_pyramid_scale, "must be in (0, 1)");
  Require(flow_levels >= 1 && flow_levels <= 8, "flow_levels", flow_levels, "must be in [1, 8]");
  Require(flow_window_px >= 3 && flow_window_px <= 63, "flow_window_px", flow_window_px,
          "must be in [3, 63]");
  Require(flow_iterations >= 1 && flow_iterations <= 20, "flow_iterations", flow_iterations,
          "must be in [1, 20]");
  Require(flow_level >= 0 && flow_level <= 3, "flow_level", flow_level, "must be in [0, 3]");
}

DepthPrediction WarpDepthPrediction(const cv::Mat& previous_depth_m, const cv::Mat& previous_image,
                                    const cv::Mat& image, const DepthWarpOptions& options) {
  options.Validate();
  if (previous_depth_m.type() != CV_32F || previous_image.size() != previous_depth_m.size() ||
      image.size() != previous_depth_m.size()) {
    throw MismatchError("depth warp", "previous depth (CV_32F) and both images must have one size");
  }
  const int w = previous_depth_m.cols, h = previous_depth_m.rows;
  cv::Mat flow;  // CV_32FC2, t → t−1
  if (options.use_flow) {
    cv::Mat from = Grey(image), to = Grey(previous_image);
    for (int l = 0; l < options.flow_level; ++l) {
      cv::Mat a, b;
      cv::pyrDown(from, a);
      cv::pyrDown(to, b);
      from = a;
      to = b;
    }
    cv::calcOpticalFlowFarneback(from, to, flow, options.flow_pyramid_scale, options.flow_levels,
                                 options.flow_window_px, options.flow_iterations, 5, 1.1, 0);
    if (options.flow_level > 0) {
      // Pixel x of the small image is pixel 2^l·x of the full one (pyrDown), so the
      // vectors scale by 2^l and are sampled at x / 2^l.
      const float scale = static_cast<float>(1 << options.flow_level);
      cv::Mat map_x(h, w, CV_32F), map_y(h, w, CV_32F);
      for (int y = 0; y < h; ++y) {
        float* mx = map_x.ptr<float>(y);
        float* my = map_y.ptr<float>(y);
        for (int x = 0; x < w; ++x) {
          mx[x] = x / scale;
          my[x] = y / scale;
        }
      }
      cv::Mat full;
      cv::remap(flow, full, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
      flow = full * scale;
    }
  }
  DepthPrediction out;
  out.depth_m = cv::Mat(h, w, CV_32F, cv::Scalar(kNaN));
  out.near_m = cv::Mat(h, w, CV_32F, cv::Scalar(kNaN));
  out.far_m = cv::Mat(h, w, CV_32F, cv::Scalar(kNaN));
  for (int y = 0; y < h; ++y) {
    const cv::Vec2f* f = flow.empty() ? nullptr : flow.ptr<cv::Vec2f>(y);
    float* z = out.depth_m.ptr<float>(y);
    float* z_near = out.near_m.ptr<float>(y);
    float* z_far = out.far_m.ptr<float>(y);
    for (int x = 0; x < w; ++x) {
      const float qx = f ? x + f[x][0] : static_cast<float>(x);
      const float qy = f ? y + f[x][1] : static_cast<float>(y);
      if (!(qx > -1.0f && qy > -1.0f && qx < w && qy < h)) continue;
      const int x0 = static_cast<int>(std::floor(qx)), y0 = static_cast<int>(std::floor(qy));
      const float ax = qx - x0, ay = qy - y0;
      // Bilinear over the valid corners (weights renormalised); the interval spans
      // the corners with a non-zero weight.
      float sum = 0, weight_sum = 0, lo = std::numeric_limits<float>::infinity(), hi = -lo;
      for (int dy = 0; dy <= 1; ++dy) {
        for (int dx = 0; dx <= 1; ++dx) {
          const int sx = x0 + dx, sy = y0 + dy;
          const float weight = (dx ? ax : 1 - ax) * (dy ? ay : 1 - ay);
          if (weight <= 0 || sx < 0 || sy < 0 || sx >= w || sy >= h) continue;
          const float d = previous_depth_m.at<float>(sy, sx);
          if (!std::isfinite(d)) continue;
          sum += weight * d;
          weight_sum += weight;
          lo = std::min(lo, d);
          hi = std::max(hi, d);
        }
      }
      if (!(weight_sum > 0)) continue;
      z[x] = std::clamp(sum / weight_sum, lo, hi);
      z_near[x] = lo;
      z_far[x] = hi;
    }
  }
  // Hole filling, one ring of pixels per iteration (reads the previous ring only).
  for (int it = 0; it < options.fill_iterations; ++it) {
    const DepthPrediction before{out.depth_m.clone(), out.near_m.clone(), out.far_m.clone()};
    int filled = 0;
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        if (std::isfinite(before.depth_m.at<float>(y, x))) continue;
        float sum = 0, lo = std::numeric_limits<float>::infinity(), hi = -lo;
        int n = 0;
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            const int sx = x + dx, sy = y + dy;
            if (sx < 0 || sy < 0 || sx >= w || sy >= h) continue;
            const float d = before.depth_m.at<float>(sy, sx);
            if (!std::isfinite(d)) continue;
            sum += d;
            lo = std::min(lo, before.near_m.at<float>(sy, sx));
            hi = std::max(hi, before.far_m.at<float>(sy, sx));
            ++n;
          }
        }
        if (n == 0) continue;
        out.depth_m.at<float>(y, x) = sum / n;
        out.near_m.at<float>(y, x) = lo;
        out.far_m.at<float>(y, x) = hi;
        ++filled;
      }
    }
    if (filled == 0) break;
  }
  return out;
}

}  // namespace hair4d
