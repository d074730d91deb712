#include "core/stereo/view_support.h"

#include <cmath>
#include <limits>
#include <string>

#include "core/stereo/label_range.h"
#include "core/util/error.h"

namespace hair4d {
namespace {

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

}  // namespace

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
    throw MismatchError("view support", "depth map is " + std::to_string(depth->depth_m.cols) +
                                            "x" + std::to_string(depth->depth_m.rows) +
                                            ", camera '" + ref.name + "' is " +
                                            std::to_string(ref.width) + "x" +
                                            std::to_string(ref.height));
  }

  ViewSupportSummary summary;
  const std::vector<int> adjacent = AdjacentViews(num_cameras, reference, cost_options.adjacent_views);
  std::vector<PairOrientationCost> pairs;
  pairs.reserve(adjacent.size());
  for (int j : adjacent) {
    pairs.emplace_back(ref, pyramids[reference], cameras[j], pyramids[j], cost_options);
  }
  DropPixels(depth, &summary.checked_px, &summary.dropped_px, [&](int x, int y, float z) {
    int supported = 0, in_mask = 0;
    for (const PairOrientationCost& pair : pairs) {
      const std::optional<double> cost = pair.Cost(Eigen::Vector2d(x, y), z);
      if (!cost) continue;
      ++in_mask;
      if (!options.max_view_cost || *cost <= *options.max_view_cost) ++supported;
      if (supported >= options.min_views) break;
    }
    if (supported >= options.min_views) return false;
    if (in_mask == 0) ++summary.outside_mask_px;
    return true;
  });
  return summary;
}

void FreeSpaceOptions::Validate() const {
  RequireOption(min_gap_m > 0, "FreeSpaceOptions", "min_gap_m", min_gap_m, "must be > 0");
  RequireOption(min_violated_views >= 1 && min_violated_views <= 16, "FreeSpaceOptions",
                "min_violated_views", min_violated_views, "must be in [1, 16]");
}

FreeSpaceSummary CheckFreeSpace(const FreeSpaceOptions& options,
                                const std::vector<const DepthMap*>& others, DepthMap* depth) {
  options.Validate();
  for (const DepthMap* other : others) {
    if (other == depth) throw MismatchError("free-space check", "a depth map cannot check itself");
    if (other->depth_m.cols != other->camera.width || other->depth_m.rows != other->camera.height) {
      throw MismatchError("free-space check", "depth map of camera '" + other->camera.name +
                                                  "' does not have the camera's size");
    }
  }
  FreeSpaceSummary summary;
  const Camera& camera = depth->camera;
  DropPixels(depth, &summary.checked_px, &summary.dropped_px, [&](int x, int y, float z) {
    const Eigen::Vector3d point = camera.BackProject(Eigen::Vector2d(x, y), z);
    int violated = 0;
    for (const DepthMap* other : others) {
      const Eigen::Vector3d in_other = other->camera.CamFromWorld(point);
      if (!(in_other.z() > 1e-9)) continue;
      const Eigen::Vector2d pixel = other->camera.ProjectCam(in_other);
      if (!other->camera.InImage(pixel)) continue;
      const float other_z = other->depth_m.at<float>(static_cast<int>(std::floor(pixel.y() + 0.5)),
                                                     static_cast<int>(std::floor(pixel.x() + 0.5)));
      if (std::isfinite(other_z) && other_z - in_other.z() > options.min_gap_m) ++violated;
    }
    return violated >= options.min_violated_views;
  });
  return summary;
}

}  // namespace hair4d
