#include "core/stereo/label_band.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>

#include "core/util/error.h"

namespace hair4d {
namespace {

void Require(bool ok, const std::string& field, double value, const std::string& rule) {
  RequireOption(ok, "LabelPropagationOptions", field, value, rule);
}

}  // namespace

void LabelPropagationOptions::Validate() const {
  Require(max_speed_m_per_s > 0 && std::isfinite(max_speed_m_per_s), "max_speed_m_per_s",
          max_speed_m_per_s, "must be finite and > 0");
  Require(margin_labels >= 0 && margin_labels <= 64, "margin_labels", margin_labels,
          "must be in [0, 64]");
  Require(temporal_weight >= 0 && std::isfinite(temporal_weight), "temporal_weight",
          temporal_weight, "must be finite and >= 0");
  Require(temporal_truncation_labels >= 1, "temporal_truncation_labels", temporal_truncation_labels,
          "must be >= 1");
}

PredictedLabels PredictLabels(const DepthPrediction& prediction, const DepthLabels& labels,
                              const cv::Mat& mask, double frame_rate_hz,
                              const LabelPropagationOptions& options) {
  options.Validate();
  const int h = mask.rows, w = mask.cols;
  if (prediction.depth_m.size() != mask.size() || prediction.near_m.size() != mask.size() ||
      prediction.far_m.size() != mask.size() || prediction.depth_m.type() != CV_32F ||
      prediction.near_m.type() != CV_32F || prediction.far_m.type() != CV_32F) {
    throw MismatchError("depth prediction", "depth, near and far must be CV_32F maps of " +
                                                std::to_string(w) + "x" + std::to_string(h));
  }
  if (!(frame_rate_hz > 0)) {
    throw OptionsError("frame_rate_hz", std::to_string(frame_rate_hz) + " must be > 0");
  }
  const double step_m = options.max_speed_m_per_s / frame_rate_hz;
  const int last = labels.count - 1;
  PredictedLabels out;
  out.band.lo = cv::Mat(h, w, CV_32S, cv::Scalar(0));
  out.band.hi = cv::Mat(h, w, CV_32S, cv::Scalar(last));
  out.label = cv::Mat(h, w, CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  double band_sum = 0;
  int mask_pixels = 0;
  for (int y = 0; y < h; ++y) {
    const uchar* m = mask.ptr<uchar>(y);
    const float* z = prediction.depth_m.ptr<float>(y);
    const float* z_near = prediction.near_m.ptr<float>(y);
    const float* z_far = prediction.far_m.ptr<float>(y);
    int* lo = out.band.lo.ptr<int>(y);
    int* hi = out.band.hi.ptr<int>(y);
    float* k = out.label.ptr<float>(y);
    for (int x = 0; x < w; ++x) {
      if (!m[x]) continue;
      ++mask_pixels;
      if (std::isfinite(z[x]) && std::isfinite(z_near[x]) && std::isfinite(z_far[x]) &&
          z_far[x] > 0) {
        const double near_m = z_near[x] - step_m;
        const double far_m = z_far[x] + step_m;
        // Labels grow with depth; a non-positive near depth is nearer than every label.
        const double lo_label = near_m > 0
                                    ? std::floor(labels.Label(near_m)) - options.margin_labels
                                    : -std::numeric_limits<double>::infinity();
        const double hi_label = std::ceil(labels.Label(far_m)) + options.margin_labels;
        if (lo_label <= last && hi_label >= 0) {
          lo[x] = static_cast<int>(std::max(0.0, lo_label));
          hi[x] = static_cast<int>(std::min<double>(last, hi_label));
          k[x] = static_cast<float>(std::clamp<double>(labels.Label(z[x]), lo[x], hi[x]));
          ++out.predicted_pixels;
        }
      }
      band_sum += hi[x] - lo[x] + 1;
    }
  }
  out.mean_band_labels = mask_pixels > 0 ? band_sum / mask_pixels : 0.0;
  return out;
}

LabelBand WidenBand(const LabelBand& band, int labels, int num_labels) {
  if (band.empty()) return band;
  LabelBand out;
  band.lo.convertTo(out.lo, CV_32S);
  band.hi.convertTo(out.hi, CV_32S);
  for (int y = 0; y < out.lo.rows; ++y) {
    int* lo = out.lo.ptr<int>(y);
    int* hi = out.hi.ptr<int>(y);
    for (int x = 0; x < out.lo.cols; ++x) {
      lo[x] = std::max(0, lo[x] - labels);
      hi[x] = std::min(num_labels - 1, hi[x] + labels);
    }
  }
  return out;
}

LabelBand IntegerBand(const LabelBand& band, int width, int height) {
  LabelBand out;
  if (band.empty()) return out;
  if (band.lo.size() != cv::Size(width, height) || band.hi.size() != cv::Size(width, height)) {
    throw MismatchError(
        "label band", "lo and hi must be " + std::to_string(width) + "x" + std::to_string(height));
  }
  band.lo.convertTo(out.lo, CV_32S);
  band.hi.convertTo(out.hi, CV_32S);
  return out;
}

}  // namespace hair4d
