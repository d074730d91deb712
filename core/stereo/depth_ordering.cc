#include "core/stereo/depth_ordering.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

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

namespace {
constexpr int kEnvelopeBlock_px = 4;       // block side, pixels
constexpr int kEnvelopeRadius_blocks = 5;  // window half-side, blocks
constexpr double kEnvelopeQuantile = 0.3;  // of the window's block medians
constexpr int kEnvelopeMinBlocks = 10;     // valid blocks a window needs

// The `quantile` of `values` (reordered); NaN when there are fewer than `min_count`.
float QuantileOrNaN(std::vector<float>* values, size_t min_count, double quantile) {
  if (values->size() < std::max<size_t>(min_count, 1))
    return std::numeric_limits<float>::quiet_NaN();
  const auto k = values->begin() + static_cast<long>(quantile * (values->size() - 1));
  std::nth_element(values->begin(), k, values->end());
  return *k;
}
}  // namespace

cv::Mat BehindOwnEnvelope(const cv::Mat& depth_m, double min_gap_m) {
  RequireOption(min_gap_m > 0, "BehindOwnEnvelope", "min_gap_m", min_gap_m, "must be > 0");
  if (depth_m.type() != CV_32F) throw MismatchError("own-envelope test", "depth map is not CV_32F");
  const int b = kEnvelopeBlock_px;
  const int bw = (depth_m.cols + b - 1) / b, bh = (depth_m.rows + b - 1) / b;
  std::vector<float> values;
  cv::Mat blocks(bh, bw, CV_32F);  // median depth of each block with a quarter of it valid
  for (int by = 0; by < bh; ++by) {
    for (int bx = 0; bx < bw; ++bx) {
      values.clear();
      for (int y = by * b; y < std::min(depth_m.rows, (by + 1) * b); ++y) {
        for (int x = bx * b; x < std::min(depth_m.cols, (bx + 1) * b); ++x) {
          const float z = depth_m.at<float>(y, x);
          if (std::isfinite(z)) values.push_back(z);
        }
      }
      blocks.at<float>(by, bx) = QuantileOrNaN(&values, (b * b + 3) / 4, 0.5);
    }
  }
  const int r = kEnvelopeRadius_blocks;
  cv::Mat envelope(bh, bw, CV_32F);
  for (int by = 0; by < bh; ++by) {
    for (int bx = 0; bx < bw; ++bx) {
      values.clear();
      for (int y = std::max(0, by - r); y <= std::min(bh - 1, by + r); ++y) {
        for (int x = std::max(0, bx - r); x <= std::min(bw - 1, bx + r); ++x) {
          const float z = blocks.at<float>(y, x);
          if (std::isfinite(z)) values.push_back(z);
        }
      }
      envelope.at<float>(by, bx) = QuantileOrNaN(&values, kEnvelopeMinBlocks, kEnvelopeQuantile);
    }
  }
  cv::Mat behind(depth_m.size(), CV_8U, cv::Scalar(0));
  for (int y = 0; y < depth_m.rows; ++y) {
    for (int x = 0; x < depth_m.cols; ++x) {
      const float z = depth_m.at<float>(y, x), near = envelope.at<float>(y / b, x / b);
      // NaN on either side compares false.
      if (z > near + min_gap_m) behind.at<uint8_t>(y, x) = 255;
    }
  }
  return behind;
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
