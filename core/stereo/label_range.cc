#include "core/stereo/label_range.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "core/util/error.h"
#include "core/util/parallel_for.h"

namespace hair4d {
namespace {

void Require(bool ok, const std::string& field, double value, const std::string& rule) {
  RequireOption(ok, "LabelRangeOptions", field, value, rule);
}

}  // namespace

void LabelRangeOptions::Validate() const {
  Require(max_labels >= 2 && max_labels <= 1024, "max_labels", max_labels, "must be in [2, 1024]");
  Require(search_depth_min_m > 0, "search_depth_min_m", search_depth_min_m, "must be > 0");
  Require(search_depth_max_m > search_depth_min_m, "search_depth_max_m", search_depth_max_m,
          "must be > search_depth_min_m");
  Require(num_depth_samples >= 8 && num_depth_samples <= 65536, "num_depth_samples",
          num_depth_samples, "must be in [8, 65536]");
  Require(max_missed_views >= 0 && max_missed_views <= 16, "max_missed_views", max_missed_views,
          "must be in [0, 16]");
  Require(pixel_stride >= 1 && pixel_stride <= 64, "pixel_stride", pixel_stride,
          "must be in [1, 64]");
  Require(margin_m >= 0 && margin_m <= 1, "margin_m", margin_m, "must be in [0, 1]");
  Require(num_threads >= 1 && num_threads <= 64, "num_threads", num_threads, "must be in [1, 64]");
}

std::vector<int> AdjacentViews(int num_cameras, int reference, const std::vector<int>& requested) {
  if (reference < 0 || reference >= num_cameras) {
    throw MismatchError("reference view", "index " + std::to_string(reference) +
                                              " is not one of the " + std::to_string(num_cameras) +
                                              " cameras");
  }
  std::vector<int> views;
  if (requested.empty()) {
    for (int i = 0; i < num_cameras; ++i) {
      if (i != reference) views.push_back(i);
    }
  } else {
    for (int i : requested) {
      if (i < 0 || i >= num_cameras || i == reference) {
        throw MismatchError("adjacent views",
                            "index " + std::to_string(i) + " is out of range or the reference");
      }
      views.push_back(i);
    }
  }
  if (views.empty()) throw MismatchError("adjacent views", "no view besides the reference");
  return views;
}

int LabelCount(const std::vector<Camera>& cameras, int reference, const DepthRange& range,
               const LabelRangeOptions& options) {
  options.Validate();
  const std::vector<int> adjacent =
      AdjacentViews(static_cast<int>(cameras.size()), reference, options.adjacent_views);
  const Camera& ref = cameras[reference];
  double max_shift_px = 0;
  for (int j : adjacent) {
    const double baseline_m = (cameras[j].Center() - ref.Center()).norm();
    const double focal_px = std::max(cameras[j].fx, cameras[j].fy);
    max_shift_px = std::max(
        max_shift_px, focal_px * baseline_m * (1.0 / range.depth_min_m - 1.0 / range.depth_max_m));
  }
  const double count = std::ceil(max_shift_px) + 1;
  return static_cast<int>(std::clamp(count, 2.0, static_cast<double>(options.max_labels)));
}

DepthLabels LabelsForRange(const std::vector<Camera>& cameras, int reference,
                           const DepthRange& range, const LabelRangeOptions& options) {
  if (!(range.depth_min_m > 0 && range.depth_max_m > range.depth_min_m)) {
    std::ostringstream text;
    text << "[" << range.depth_min_m << ", " << range.depth_max_m
         << "] m is not 0 < depth_min_m < depth_max_m";
    throw MismatchError("depth range", text.str());
  }
  DepthLabels labels;
  labels.depth_min_m = range.depth_min_m;
  labels.depth_max_m = range.depth_max_m;
  labels.count = LabelCount(cameras, reference, range, options);
  return labels;
}

std::optional<DepthRange> VisualHullDepthRange(const std::vector<Camera>& cameras,
                                               const std::vector<cv::Mat>& masks, int reference,
                                               const LabelRangeOptions& options) {
  options.Validate();
  const std::vector<int> adjacent =
      AdjacentViews(static_cast<int>(cameras.size()), reference, options.adjacent_views);
  if (masks.size() != cameras.size()) {
    throw MismatchError("visual hull masks", std::to_string(masks.size()) + " masks for " +
                                                 std::to_string(cameras.size()) + " cameras");
  }
  for (size_t i = 0; i < masks.size(); ++i) {
    if (masks[i].type() != CV_8UC1 || masks[i].cols != cameras[i].width ||
        masks[i].rows != cameras[i].height) {
      throw MismatchError("visual hull mask " + std::to_string(i),
                          "expected CV_8UC1 " + std::to_string(cameras[i].width) + "x" +
                              std::to_string(cameras[i].height));
    }
  }
  const Camera& ref = cameras[reference];
  const cv::Mat& ref_mask = masks[reference];
  const int samples = options.num_depth_samples;
  // At least one adjacent mask must agree, however many may miss.
  const int max_missed = std::min(options.max_missed_views, static_cast<int>(adjacent.size()) - 1);
  const double u_near = 1.0 / options.search_depth_min_m;
  const double u_far = 1.0 / options.search_depth_max_m;
  // The sampled rows y = i · stride interleave over the workers, each with its own running
  // range: a sample inside the range found so far cannot widen it, so the merged range is
  // the same for any number of workers.
  const int stride = options.pixel_stride;
  const int num_rows = (ref_mask.rows + stride - 1) / stride;
  const int num_workers = NumWorkers(num_rows, options.num_threads);
  std::vector<double> lows(num_workers, std::numeric_limits<double>::infinity());
  std::vector<double> highs(num_workers, -std::numeric_limits<double>::infinity());
  auto worker = [&](const WorkerShare& rows) {
    const int t = rows.worker();
    double z_min = lows[t], z_max = highs[t];
    for (const int row : rows) {
      const int y = row * stride;
      const uchar* m = ref_mask.ptr<uchar>(y);
      for (int x = 0; x < ref_mask.cols; x += stride) {
        if (!m[x]) continue;
        const Eigen::Vector2d pixel(x, y);
        for (int s = 0; s < samples; ++s) {
          const double z = 1.0 / (u_near + (u_far - u_near) * s / (samples - 1));
          if (z >= z_min && z <= z_max) continue;  // cannot widen the range
          const Eigen::Vector3d point = ref.BackProject(pixel, z);
          int missed = 0;
          for (int j : adjacent) {
            const std::optional<Eigen::Vector2d> p = cameras[j].Project(point);
            const bool inside = p && cameras[j].InImage(*p) &&
                                masks[j].at<uchar>(static_cast<int>(std::floor(p->y() + 0.5)),
                                                   static_cast<int>(std::floor(p->x() + 0.5))) != 0;
            if (!inside && ++missed > max_missed) break;
          }
          if (missed > max_missed) continue;
          z_min = std::min(z_min, z);
          z_max = std::max(z_max, z);
        }
      }
    }
    lows[t] = z_min;
    highs[t] = z_max;
  };
  ParallelFor(0, num_rows, options.num_threads, Split::kInterleaved, worker);
  const double z_min = *std::min_element(lows.begin(), lows.end());
  const double z_max = *std::max_element(highs.begin(), highs.end());
  if (!(z_min <= z_max)) return std::nullopt;
  DepthRange range;
  range.depth_min_m = std::max(z_min - options.margin_m, 0.5 * z_min);
  range.depth_max_m = z_max + options.margin_m;
  if (range.depth_max_m <= range.depth_min_m) range.depth_max_m = range.depth_min_m * 1.01;
  return range;
}

}  // namespace hair4d
