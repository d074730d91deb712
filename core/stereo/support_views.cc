#include "core/stereo/support_views.h"

#include <opencv2/imgproc.hpp>
#include <algorithm>
#include <string>

#include "core/util/error.h"

namespace hair4d {
namespace {

Rig DownsampledRig(const Rig& rig, int level) {
  Rig out = rig;
  for (Camera& camera : out.cameras) camera = DownsampledCamera(camera, level);
  return out;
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
                                        const SupportViewOptions& support) {
  FrameStereoOptions out = options;
  out.optimizer = support.optimizer;
  const int step = 1 << support.level;
  out.ncc_cost.window_radius_px = std::max(1, (options.ncc_cost.window_radius_px + step / 2) / step);
  out.aggregation.radius_px = std::max(1, (options.aggregation.radius_px + step / 2) / step);
  return out;
}

void SupportViewOptions::Validate() const {
  if (level < 0 || level > 3) {
    throw OptionsError("SupportViewOptions.level", std::to_string(level) + " is not in [0, 3]");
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

SupportViews::SupportViews(const Rig& rig, const FrameStereoOptions& options,
                           const SupportViewOptions& support)
    : level_((support.Validate(), support.level)),
      full_cameras_(rig.cameras),
      rig_(DownsampledRig(rig, support.level)),
      num_levels_(options.orientation.num_levels),
      orientation_options_(options.orientation),
      stereo_(rig_, SupportStereoOptions(options, support)) {}

std::vector<DepthMap> SupportViews::Reconstruct(const std::vector<cv::Mat>& images,
                                                const std::vector<OrientationPyramid>& pyramids,
                                                int reference,
                                                const std::vector<DepthPrediction>& predictions,
                                                std::vector<FrameStereoSummary>* summaries) {
  if (images.size() != full_cameras_.size() || pyramids.size() != images.size() ||
      (!predictions.empty() && predictions.size() != images.size())) {
    throw MismatchError("support views", std::to_string(images.size()) + " images, " +
                                             std::to_string(pyramids.size()) + " pyramids and " +
                                             std::to_string(predictions.size()) +
                                             " predictions for a rig of " +
                                             std::to_string(full_cameras_.size()) + " cameras");
  }
  const int num_levels = num_levels_;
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
    FrameStereoSummary summary;
    maps.push_back(stereo_.Reconstruct(v, &summary, prediction));
    if (summaries != nullptr) summaries->push_back(summary);
  }
  return maps;
}

}  // namespace hair4d
