#include "core/stereo/depth_ordering.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/stereo/internal/drop_pixels.h"
#include "core/util/error.h"

namespace hair4d {
using internal::DropPixels;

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
  DropPixels(depth, &summary.checked_pixels, &summary.dropped_pixels, [&](int x, int y, float z) {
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

void OcclusionOptions::Validate() const {
  RequireOption(min_gap_m > 0, "OcclusionOptions", "min_gap_m", min_gap_m, "must be > 0");
  RequireOption(min_views >= 1 && min_views <= 16, "OcclusionOptions", "min_views", min_views,
                "must be in [1, 16]");
  RequireOption(splat_radius_px >= 0 && splat_radius_px <= 8, "OcclusionOptions", "splat_radius_px",
                splat_radius_px, "must be in [0, 8]");
}

cv::Mat CountOccludingViews(const OcclusionOptions& options, const Camera& camera,
                            const cv::Mat& depth_m, const std::vector<const DepthMap*>& others,
                            cv::Mat* nearest_m) {
  options.Validate();
  if (depth_m.type() != CV_32F || depth_m.cols != camera.width || depth_m.rows != camera.height) {
    throw MismatchError("occlusion check",
                        "depth map is " + std::to_string(depth_m.cols) + "x" +
                            std::to_string(depth_m.rows) + ", camera '" + camera.name + "' is " +
                            std::to_string(camera.width) + "x" + std::to_string(camera.height));
  }
  const int r = options.splat_radius_px;
  cv::Mat count(depth_m.size(), CV_8U, cv::Scalar(0));
  cv::Mat nearest(depth_m.size(), CV_32F);  // per other map: its nearest point per pixel
  if (nearest_m != nullptr) {
    nearest_m->create(depth_m.size(), CV_32F);
    nearest_m->setTo(std::numeric_limits<float>::quiet_NaN());
  }
  for (const DepthMap* other : others) {
    nearest.setTo(std::numeric_limits<float>::infinity());
    for (int y = 0; y < other->depth_m.rows; ++y) {
      const float* z = other->depth_m.ptr<float>(y);
      for (int x = 0; x < other->depth_m.cols; ++x) {
        if (!std::isfinite(z[x]) || !(z[x] > 0)) continue;
        const Eigen::Vector3d in_camera =
            camera.CamFromWorld(other->camera.BackProject(Eigen::Vector2d(x, y), z[x]));
        if (!(in_camera.z() > 1e-9)) continue;
        const Eigen::Vector2d pixel = camera.ProjectCam(in_camera);
        if (!(std::abs(pixel.x()) < 1e6 && std::abs(pixel.y()) < 1e6)) continue;
        const int px = static_cast<int>(std::floor(pixel.x() + 0.5));
        const int py = static_cast<int>(std::floor(pixel.y() + 0.5));
        const float pz = static_cast<float>(in_camera.z());
        for (int v = std::max(py - r, 0); v <= std::min(py + r, camera.height - 1); ++v) {
          float* row = nearest.ptr<float>(v);
          for (int u = std::max(px - r, 0); u <= std::min(px + r, camera.width - 1); ++u) {
            row[u] = std::min(row[u], pz);
          }
        }
      }
    }
    for (int y = 0; y < depth_m.rows; ++y) {
      const float* z = depth_m.ptr<float>(y);
      const float* near = nearest.ptr<float>(y);
      uchar* n = count.ptr<uchar>(y);
      float* occluder = nearest_m != nullptr ? nearest_m->ptr<float>(y) : nullptr;
      for (int x = 0; x < depth_m.cols; ++x) {
        if (!std::isfinite(z[x]) || !(near[x] < z[x] - options.min_gap_m)) continue;
        if (n[x] < 255) ++n[x];
        // NaN compares false: the first occluding view sets it.
        if (occluder != nullptr && !(occluder[x] <= near[x])) occluder[x] = near[x];
      }
    }
  }
  return count;
}

OcclusionSummary CheckOcclusion(const OcclusionOptions& options,
                                const std::vector<const DepthMap*>& others, DepthMap* depth) {
  for (const DepthMap* other : others) {
    if (other == depth) throw MismatchError("occlusion check", "a depth map cannot check itself");
  }
  const cv::Mat count = CountOccludingViews(options, depth->camera, depth->depth_m, others);
  OcclusionSummary summary;
  DropPixels(depth, &summary.checked_pixels, &summary.dropped_pixels,
             [&](int x, int y, float) { return count.at<uchar>(y, x) >= options.min_views; });
  return summary;
}

int WidenOccludedPrediction(const OcclusionOptions& options, const Camera& camera,
                            const std::vector<const DepthMap*>& others,
                            DepthPrediction* prediction) {
  if (prediction->empty()) return 0;
  cv::Mat occluder;
  const cv::Mat count =
      CountOccludingViews(options, camera, prediction->depth_m, others, &occluder);
  int widened = 0;
  for (int y = 0; y < count.rows; ++y) {
    const uchar* n = count.ptr<uchar>(y);
    const float* nearest = occluder.ptr<float>(y);
    float* near = prediction->near_m.ptr<float>(y);
    for (int x = 0; x < count.cols; ++x) {
      if (n[x] < options.min_views) continue;
      ++widened;
      near[x] = std::min(near[x], nearest[x]);
    }
  }
  return widened;
}

}  // namespace hair4d
