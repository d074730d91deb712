#include "core/stereo/support_maps.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <string>

#include "core/util/error.h"

namespace hair4d {
namespace {

Rig DownsampledRig(const Rig& rig, int level) {
  Rig out = rig;
  for (Camera& camera : out.cameras) camera = DownsampledCamera(camera, level);
  return out;
}

// The map of a view not solved this frame: its prediction inside its mask.
DepthMap CarriedMap(const Camera& camera, const DepthPrediction& prediction, const cv::Mat& mask,
                    FrameStereoSummary* summary) {
  DepthMap map;
  map.camera = camera;
  map.depth_m = cv::Mat(camera.height, camera.width, CV_32F,
                        cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  map.confidence = cv::Mat::zeros(camera.height, camera.width, CV_32F);
  double z_min = std::numeric_limits<double>::infinity(), z_max = 0;
  for (int y = 0; y < camera.height; ++y) {
    const float* z = prediction.depth_m.ptr<float>(y);
    const uchar* m = mask.ptr<uchar>(y);
    float* out = map.depth_m.ptr<float>(y);
    float* c = map.confidence.ptr<float>(y);
    for (int x = 0; x < camera.width; ++x) {
      if (m[x]) ++summary->hair_pixels;
      if (!m[x] || !std::isfinite(z[x])) continue;
      out[x] = z[x];
      c[x] = 1.0f;
      z_min = std::min(z_min, static_cast<double>(z[x]));
      z_max = std::max(z_max, static_cast<double>(z[x]));
      ++summary->valid_pixels;
    }
  }
  summary->propagated = true;
  if (summary->valid_pixels > 0) {
    map.labels.depth_min_m = z_min;
    map.labels.depth_max_m = z_max;
  }
  return map;
}

}  // namespace

cv::Mat DownsampledImage(const cv::Mat& image, int level) {
  cv::Mat out = image;
  for (int l = 0; l < level; ++l) {
    cv::Mat smaller;
    cv::pyrDown(out, smaller);
    out = smaller;
  }
  return out;
}

FrameStereoOptions SupportStereoOptions(const FrameStereoOptions& options,
                                        const SupportMapOptions& support) {
  FrameStereoOptions out = options;
  out.optimizer = support.optimizer;
  const int step = 1 << support.level;
  out.ncc_cost.window_radius_px =
      std::max(1, (options.ncc_cost.window_radius_px + step / 2) / step);
  out.aggregation.radius_px = std::max(1, (options.aggregation.radius_px + step / 2) / step);
  return out;
}

void SupportMapOptions::Validate() const {
  if (level < 0 || level > 3) {
    throw OptionsError("SupportMapOptions.level", std::to_string(level) + " is not in [0, 3]");
  }
  if (solve_interval < 1 || solve_interval > 64) {
    throw OptionsError("SupportMapOptions.solve_interval",
                       std::to_string(solve_interval) + " is not in [1, 64]");
  }
}

Camera DownsampledCamera(const Camera& camera, int level) {
  const int step = 1 << level;
  Camera out = camera;
  out.width = (camera.width + step - 1) / step;
  out.height = (camera.height + step - 1) / step;
  out.fx = camera.fx / step;
  out.fy = camera.fy / step;
  out.cx = camera.cx / step;
  out.cy = camera.cy / step;
  return out;
}

SupportMaps::SupportMaps(const Rig& rig, const FrameStereoOptions& options,
                         const SupportMapOptions& support)
    : level_((support.Validate(), support.level)),
      solve_interval_(support.solve_interval),
      full_cameras_(rig.cameras),
      rig_(DownsampledRig(rig, support.level)),
      orientation_options_(options.orientation),
      stereo_(rig_, SupportStereoOptions(options, support)) {}

std::vector<DepthMap> SupportMaps::Reconstruct(const std::vector<cv::Mat>& images,
                                               const std::vector<OrientationPyramid>& pyramids,
                                               int reference,
                                               const std::vector<DepthPrediction>& predictions,
                                               std::vector<FrameStereoSummary>* summaries,
                                               int frame) {
  if (images.size() != full_cameras_.size() || pyramids.size() != images.size() ||
      (!predictions.empty() && predictions.size() != images.size())) {
    throw MismatchError("support views", std::to_string(images.size()) + " images, " +
                                             std::to_string(pyramids.size()) + " pyramids and " +
                                             std::to_string(predictions.size()) +
                                             " predictions for a rig of " +
                                             std::to_string(full_cameras_.size()) + " cameras");
  }
  const int num_levels = orientation_options_.num_levels;
  std::vector<cv::Mat> small_images(images.size());
  std::vector<OrientationPyramid> small_pyramids(images.size());
  for (size_t v = 0; v < images.size(); ++v) {
    const Camera& full = full_cameras_[v];
    if (images[v].cols != full.width || images[v].rows != full.height) {
      throw MismatchError("camera '" + full.name + "'",
                          "image is " + std::to_string(images[v].cols) + "x" +
                              std::to_string(images[v].rows) + ", rig.json says " +
                              std::to_string(full.width) + "x" + std::to_string(full.height));
    }
    // Levels level_ .. level_ + L − 1 of the full-resolution pyramid, the missing
    // coarsest ones computed here.
    OrientationPyramid pyramid = pyramids[v];
    ExtendOrientationPyramid(images[v], stereo_.bank(), orientation_options_, level_ + num_levels,
                             &pyramid);
    small_pyramids[v].levels.assign(pyramid.levels.begin() + level_, pyramid.levels.end());
    small_images[v] = DownsampledImage(images[v], level_);
  }
  stereo_.SetFramePyramids(small_images, small_pyramids);
  std::vector<DepthMap> maps;
  if (summaries != nullptr) summaries->clear();
  for (int v = 0; v < static_cast<int>(full_cameras_.size()); ++v) {
    if (v == reference) continue;
    const DepthPrediction* prediction =
        predictions.empty() || predictions[v].empty() ? nullptr : &predictions[v];
    const Camera& camera = rig_.cameras[v];
    if (prediction != nullptr &&
        (prediction->depth_m.cols != camera.width || prediction->depth_m.rows != camera.height ||
         prediction->depth_m.type() != CV_32F)) {
      throw MismatchError("camera '" + camera.name + "'",
                          "a support map's prediction must be CV_32F " +
                              std::to_string(camera.width) + "x" + std::to_string(camera.height));
    }
    FrameStereoSummary summary;
    if (Solves(frame, v, prediction != nullptr)) {
      maps.push_back(stereo_.Reconstruct(v, &summary, prediction));
    } else {
      maps.push_back(CarriedMap(camera, *prediction, stereo_.masks()[v], &summary));
    }
    if (summaries != nullptr) summaries->push_back(summary);
  }
  return maps;
}

}  // namespace hair4d
