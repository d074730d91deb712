// Invalidating pixels of a depth map, shared by the clean-up tests (view_support.cc,
// depth_ordering.cc). Not part of the public API.
#pragma once

#include <cmath>
#include <limits>

#include "core/stereo/depth_map.h"

namespace hair4d::internal {

// Visits every valid pixel of `depth` (counted in *checked); where `drop(x, y,
// z)` is true the pixel is invalidated (depth NaN, confidence 0) and counted
// in *dropped.
template <typename Drop>
void DropPixels(DepthMap* depth, int* checked, int* dropped, Drop drop) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int y = 0; y < depth->depth_m.rows; ++y) {
    float* z = depth->depth_m.ptr<float>(y);
    float* confidence = depth->confidence.empty() ? nullptr : depth->confidence.ptr<float>(y);
    for (int x = 0; x < depth->depth_m.cols; ++x) {
      if (!std::isfinite(z[x]) || !(z[x] > 0)) continue;
      ++*checked;
      if (!drop(x, y, z[x])) continue;
      ++*dropped;
      z[x] = nan;
      if (confidence != nullptr) confidence[x] = 0.0f;
    }
  }
}

}  // namespace hair4d::internal
