#include "core/stereo/view_support.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/stereo/internal/drop_pixels.h"
#include "core/stereo/label_range.h"
#include "core/util/error.h"

namespace hair4d {
using internal::DropPixels;

void ViewSupportOptions::Validate() const {
  if (max_view_cost) {
    RequireOption(*max_view_cost > 0 && *max_view_cost <= 2, "ViewSupportOptions", "max_view_cost",
                  *max_view_cost, "must be in (0, 2] when set");
  }
  RequireOption(min_views >= 1 && min_views <= 16, "ViewSupportOptions", "min_views", min_views,
                "must be in [1, 16]");
}

ViewSupportSummary CheckViewSupport(const ViewSupportOptions& options,
                                    const OrientationCostOptions& cost_options,
                                    const std::vector<Camera>& cameras,
                                    const std::vector<OrientationPyramid>& pyramids, int reference,
                                    DepthMap* depth) {
  options.Validate();
  cost_options.Validate();
  const int num_cameras = static_cast<int>(cameras.size());
  if (pyramids.size() != cameras.size()) {
    throw MismatchError("view support", std::to_string(pyramids.size()) + " pyramids for " +
                                            std::to_string(cameras.size()) + " cameras");
  }
  if (reference < 0 || reference >= num_cameras) {
    throw MismatchError("view support", "reference " + std::to_string(reference) +
                                            " is not one of " + std::to_string(num_cameras) +
                                            " cameras");
  }
  const Camera& ref = cameras[reference];
  if (depth->depth_m.cols != ref.width || depth->depth_m.rows != ref.height) {
    throw MismatchError("view support",
                        "depth map is " + std::to_string(depth->depth_m.cols) + "x" +
                            std::to_string(depth->depth_m.rows) + ", camera '" + ref.name +
                            "' is " + std::to_string(ref.width) + "x" + std::to_string(ref.height));
  }

  ViewSupportSummary summary;
  const std::vector<int> adjacent =
      AdjacentViews(num_cameras, reference, cost_options.adjacent_views);
  std::vector<PairOrientationCost> pairs;
  pairs.reserve(adjacent.size());
  for (int j : adjacent) {
    pairs.emplace_back(ref, pyramids[reference], cameras[j], pyramids[j], cost_options);
  }
  DropPixels(depth, &summary.checked_pixels, &summary.dropped_pixels, [&](int x, int y, float z) {
    int supported = 0, in_mask = 0;
    for (const PairOrientationCost& pair : pairs) {
      const std::optional<double> cost = pair.Cost(Eigen::Vector2d(x, y), z);
      if (!cost) continue;
      ++in_mask;
      if (!options.max_view_cost || *cost <= *options.max_view_cost) ++supported;
      if (supported >= options.min_views) break;
    }
    if (supported >= options.min_views) return false;
    if (in_mask == 0) ++summary.outside_mask_pixels;
    return true;
  });
  return summary;
}

}  // namespace hair4d
