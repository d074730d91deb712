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

// Keeps the pixels (x, y) with x, y multiples of 2^level.
cv::Mat DownsampledMask(const cv::Mat& mask, int level) {
  const int step = 1 << level;
  cv::Mat out((mask.rows + step - 1) / step, (mask.cols + step - 1) / step, CV_8U);
  for (int y = 0; y < out.rows; ++y) {
    const uchar* in = mask.ptr<uchar>(y * step);
    uchar* row = out.ptr<uchar>(y);
    for (int x = 0; x < out.cols; ++x) row[x] = in[x * step];
  }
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
      stereo_(rig_, SupportStereoOptions(options, support)) {}

std::vector<DepthMap> SupportViews::Reconstruct(const std::vector<cv::Mat>& images,
                                                const std::vector<cv::Mat>& masks, int reference,
                                                const std::vector<DepthPrediction>& predictions,
                                                std::vector<FrameStereoSummary>* summaries) {
  if (images.size() != full_cameras_.size() || masks.size() != images.size() ||
      (!predictions.empty() && predictions.size() != images.size())) {
    throw MismatchError("support views", std::to_string(images.size()) + " images, " +
                                             std::to_string(masks.size()) + " masks and " +
                                             std::to_string(predictions.size()) +
                                             " predictions for a rig of " +
                                             std::to_string(full_cameras_.size()) + " cameras");
  }
  std::vector<cv::Mat> small_images(images.size()), small_masks(masks.size());
  for (size_t v = 0; v < images.size(); ++v) {
    const Camera& full = full_cameras_[v];
    if (images[v].cols != full.width || images[v].rows != full.height) {
      throw MismatchError("camera '" + full.name + "'",
                          "image is " + std::to_string(images[v].cols) + "x" +
                              std::to_string(images[v].rows) + ", rig.json says " +
                              std::to_string(full.width) + "x" + std::to_string(full.height));
    }
    if (masks[v].size() != images[v].size() || masks[v].type() != CV_8U) {
      throw MismatchError("camera '" + full.name + "'",
                          "support views need a CV_8U mask of the image's size");
    }
    small_images[v] = DownsampledImage(images[v], level_);
    small_masks[v] = DownsampledMask(masks[v], level_);
  }
  stereo_.SetFrame(small_images, small_masks);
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
