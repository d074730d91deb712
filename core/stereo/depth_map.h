// Depth map of one reference view, the result of core/stereo. Depth is z along
// the camera's optical axis, in metres (DESIGN.md conventions); NaN marks pixels
// without a depth. Pixel (x, y) is the centre of column x, row y.
#pragma once

#include <cmath>
#include <opencv2/core.hpp>

#include "core/geometry/camera.h"
#include "core/stereo/depth_labels.h"

namespace hair4d {

struct DepthMap {
  cv::Mat depth_m;     // CV_32F, camera.height × camera.width, NaN = invalid
  cv::Mat confidence;  // CV_32F in [0, 1], 0 where depth is invalid
  DepthLabels labels;  // the label set the depth was estimated on
  Camera camera;       // the reference view
  // CV_8U, 255 where a valid depth lies behind other views' surfaces (the surface occlusion
  // check of pipeline/options.h): not the outer layer of the hair; empty = none marked.
  cv::Mat hidden;

  int width() const { return depth_m.cols; }
  int height() const { return depth_m.rows; }
  bool Valid(int x, int y) const { return !std::isnan(depth_m.at<float>(y, x)); }
};

// A copy of `depth` without the pixels it marks hidden: the outer layer.
inline DepthMap OuterLayer(const DepthMap& depth) {
  DepthMap outer = depth;
  if (depth.hidden.empty()) return outer;
  outer.depth_m = depth.depth_m.clone();
  outer.confidence = depth.confidence.clone();
  outer.depth_m.setTo(std::nanf(""), depth.hidden);
  if (!outer.confidence.empty()) outer.confidence.setTo(0.0f, depth.hidden);
  outer.hidden = cv::Mat();
  return outer;
}

}  // namespace hair4d
