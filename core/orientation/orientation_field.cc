#include "core/orientation/orientation_field.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>

#include "core/util/error.h"
#include "core/util/statistics.h"

namespace hair4d {
namespace {

void Require(bool ok, const std::string& field, double value, const std::string& rule) {
  RequireOption(ok, "OrientationFieldOptions", field, value, rule);
}

// CV_8U mask of the image size, 255 = hair; all hair when `mask` is empty.
cv::Mat HairMask(const cv::Mat& mask, const cv::Size& size) {
  if (mask.empty()) return cv::Mat(size, CV_8U, cv::Scalar(255));
  if (mask.size() != size || mask.type() != CV_8UC1) {
    throw MismatchError("orientation mask", "expected CV_8UC1 " + std::to_string(size.width) + "x" +
                                                std::to_string(size.height) + ", got " +
                                                std::to_string(mask.cols) + "x" +
                                                std::to_string(mask.rows) + " of type " +
                                                std::to_string(mask.type()));
  }
  cv::Mat binary;
  cv::compare(mask, 0, binary, cv::CMP_GT);
  return binary;
}

}  // namespace

void OrientationFieldOptions::Validate() const {
  Require(num_levels >= 1 && num_levels <= 8, "num_levels", num_levels, "must be in [1, 8]");
  Require(confidence_percentile > 0 && confidence_percentile <= 1, "confidence_percentile",
          confidence_percentile, "must be in (0, 1]");
  Require(smoothing_sigma_px == 0 || (smoothing_sigma_px >= 0.5 && smoothing_sigma_px <= 16),
          "smoothing_sigma_px", smoothing_sigma_px, "must be 0 (off) or in [0.5, 16]");
}

bool OrientationField::Sample(double x, double y, float* re_out, float* im_out) const {
  if (!(x >= 0 && y >= 0 && x <= width() - 1 && y <= height() - 1)) return false;
  const int x0 = std::min(static_cast<int>(x), std::max(width() - 2, 0));
  const int y0 = std::min(static_cast<int>(y), std::max(height() - 2, 0));
  const int x1 = std::min(x0 + 1, width() - 1), y1 = std::min(y0 + 1, height() - 1);
  const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
  const float w00 = (1 - fx) * (1 - fy), w01 = fx * (1 - fy), w10 = (1 - fx) * fy, w11 = fx * fy;
  const float* re0 = re.ptr<float>(y0);
  const float* re1 = re.ptr<float>(y1);
  const float* im0 = im.ptr<float>(y0);
  const float* im1 = im.ptr<float>(y1);
  *re_out = w00 * re0[x0] + w01 * re0[x1] + w10 * re1[x0] + w11 * re1[x1];
  *im_out = w00 * im0[x0] + w01 * im0[x1] + w10 * im1[x0] + w11 * im1[x1];
  return true;
}

cv::Mat GreyImage(const cv::Mat& image) {
  const int depth = image.depth();
  if (image.empty() || (image.channels() != 1 && image.channels() != 3) ||
      (depth != CV_8U && depth != CV_16U && depth != CV_32F)) {
    throw MismatchError("orientation image",
                        "expected a non-empty CV_8U, CV_16U or CV_32F image with 1 or 3 "
                        "channels, got type " +
                            std::to_string(image.type()));
  }
  cv::Mat grey;
  if (image.channels() == 3) {
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  } else {
    grey = image;
  }
  const double scale = depth == CV_8U ? 1.0 / 255.0 : depth == CV_16U ? 1.0 / 65535.0 : 1.0;
  cv::Mat result;
  grey.convertTo(result, CV_32F, scale);
  return result;
}

namespace {

// The `percentile` quantile of `values` over the mask's pixels (0 for an empty mask).
float MaskQuantile(const cv::Mat& values, const cv::Mat& mask, double percentile) {
  std::vector<float> inside;
  inside.reserve(static_cast<size_t>(cv::countNonZero(mask)));
  for (int y = 0; y < values.rows; ++y) {
    const float* v = values.ptr<float>(y);
    const uchar* m = mask.ptr<uchar>(y);
    for (int x = 0; x < values.cols; ++x) {
      if (m[x]) inside.push_back(v[x]);
    }
  }
  if (inside.empty()) return 0.0f;
  return Quantile(inside, percentile);
}

}  // namespace

OrientationField SmoothOrientationField(const OrientationField& input, double sigma_px,
                                        SmoothedConfidence confidence,
                                        double confidence_percentile) {
  RequireOption(sigma_px >= 0.5 && sigma_px <= 16, "SmoothOrientationField", "sigma_px", sigma_px,
                "must be in [0.5, 16]");
  RequireOption(confidence_percentile > 0 && confidence_percentile <= 1, "SmoothOrientationField",
                "confidence_percentile", confidence_percentile, "must be in (0, 1]");
  OrientationField out;
  out.mask = input.mask.clone();
  out.re = input.re.clone();
  out.im = input.im.clone();
  out.confidence = input.confidence.clone();
  out.theta = input.theta.clone();
  cv::Mat weight, weight_sum, re, im, magnitude;
  out.mask.convertTo(weight, CV_32F, 1.0 / 255.0);
  cv::GaussianBlur(weight, weight_sum, cv::Size(), sigma_px, sigma_px, cv::BORDER_CONSTANT);
  cv::GaussianBlur(out.re, re, cv::Size(), sigma_px, sigma_px, cv::BORDER_CONSTANT);
  cv::GaussianBlur(out.im, im, cv::Size(), sigma_px, sigma_px, cv::BORDER_CONSTANT);
  cv::Mat safe_sum = cv::max(weight_sum, 1e-6);
  cv::divide(re, safe_sum, re);
  cv::divide(im, safe_sum, im);
  cv::magnitude(re, im, magnitude);
  const float quantile = MaskQuantile(magnitude, out.mask, confidence_percentile);
  const float scale = quantile > 0 ? 1.0f / quantile : 0.0f;
  // Coherence: |G ∗ O| / (G ∗ |O|); the mask's normalisation cancels in the ratio.
  cv::Mat mean_length;
  if (confidence == SmoothedConfidence::kCoherence) {
    cv::Mat length;
    cv::magnitude(input.re, input.im, length);
    cv::GaussianBlur(length, mean_length, cv::Size(), sigma_px, sigma_px, cv::BORDER_CONSTANT);
    cv::divide(mean_length, safe_sum, mean_length);
  }
  for (int y = 0; y < re.rows; ++y) {
    const uchar* m = out.mask.ptr<uchar>(y);
    const float* r = re.ptr<float>(y);
    const float* i = im.ptr<float>(y);
    const float* mag = magnitude.ptr<float>(y);
    float* out_re = out.re.ptr<float>(y);
    float* out_im = out.im.ptr<float>(y);
    float* conf = out.confidence.ptr<float>(y);
    float* theta = out.theta.ptr<float>(y);
    const float* length = mean_length.empty() ? nullptr : mean_length.ptr<float>(y);
    for (int x = 0; x < re.cols; ++x) {
      if (!m[x]) continue;  // θ outside the mask stays the filter's
      const float f = length != nullptr
                          ? (length[x] > 0 ? std::min(1.0f, mag[x] / length[x]) : 0.0f)
                          : std::min(1.0f, mag[x] * scale);
      double angle = 0.5 * std::atan2(i[x], r[x]);
      if (angle < 0) angle += M_PI;
      if (angle >= M_PI) angle -= M_PI;
      theta[x] = static_cast<float>(angle);
      conf[x] = f;
      const float norm = mag[x] > 0 ? f / mag[x] : 0.0f;
      out_re[x] = r[x] * norm;
      out_im[x] = i[x] * norm;
    }
  }
  return out;
}

OrientationField ComputeOrientationField(const cv::Mat& image, const cv::Mat& mask,
                                         const FilterBank& bank,
                                         const OrientationFieldOptions& options) {
  options.Validate();
  const cv::Mat grey = GreyImage(image);
  const int w = grey.cols, h = grey.rows;
  OrientationField field;
  field.mask = HairMask(mask, grey.size());
  const BankMaxResponse response = bank.MaxResponse(grey, field.mask);

  // Normalisation: the percentile of F inside the mask.
  const float quantile = MaskQuantile(response.best, field.mask, options.confidence_percentile);
  const float scale = quantile > 0 ? 1.0f / quantile : 0.0f;

  field.re.create(h, w, CV_32F);
  field.im.create(h, w, CV_32F);
  field.confidence.create(h, w, CV_32F);
  field.theta.create(h, w, CV_32F);
  const int num = bank.num_orientations();
  const double bin_rad = M_PI / num;
  for (int y = 0; y < h; ++y) {
    const float* best = response.best.ptr<float>(y);
    const float* left = response.left.ptr<float>(y);
    const float* right = response.right.ptr<float>(y);
    const int* index = response.best_index.ptr<int>(y);
    const uchar* m = field.mask.ptr<uchar>(y);
    float* re = field.re.ptr<float>(y);
    float* im = field.im.ptr<float>(y);
    float* conf = field.confidence.ptr<float>(y);
    float* theta = field.theta.ptr<float>(y);
    for (int x = 0; x < w; ++x) {
      // Parabola through (n*-1, l), (n*, c), (n*+1, r): vertex offset in bins.
      const double l = left[x], c = best[x], r = right[x];
      const double curvature = l - 2 * c + r;
      double offset = curvature < 0 ? 0.5 * (l - r) / curvature : 0.0;
      offset = std::clamp(offset, -0.5, 0.5);
      double angle = (index[x] + offset) * bin_rad;
      if (angle < 0) angle += M_PI;
      if (angle >= M_PI) angle -= M_PI;
      theta[x] = static_cast<float>(angle);
      const float f = m[x] ? std::min(1.0f, best[x] * scale) : 0.0f;
      conf[x] = f;
      re[x] = f * static_cast<float>(std::cos(2 * angle));
      im[x] = f * static_cast<float>(std::sin(2 * angle));
    }
  }
  if (options.smoothing_sigma_px > 0) {
    return SmoothOrientationField(field, options.smoothing_sigma_px, SmoothedConfidence::kResponse,
                                  options.confidence_percentile);
  }
  return field;
}

namespace {

// The mask of the level below `mask`: blurred by cv::pyrDown, kept where ≥ 0.5.
cv::Mat CoarserMask(const cv::Mat& mask) {
  cv::Mat mask_float, mask_smaller, out;
  mask.convertTo(mask_float, CV_32F, 1.0 / 255.0);
  cv::pyrDown(mask_float, mask_smaller);
  cv::compare(mask_smaller, 0.5, out, cv::CMP_GE);
  return out;
}

}  // namespace

OrientationPyramid ComputeOrientationPyramid(const cv::Mat& image, const cv::Mat& mask,
                                             const FilterBank& bank,
                                             const OrientationFieldOptions& options) {
  options.Validate();
  const cv::Mat grey = GreyImage(image);
  OrientationPyramid pyramid;
  pyramid.levels.reserve(options.num_levels);
  pyramid.levels.push_back(
      ComputeOrientationField(grey, HairMask(mask, grey.size()), bank, options));
  ExtendOrientationPyramid(grey, bank, options, options.num_levels, &pyramid);
  return pyramid;
}

void ExtendOrientationPyramid(const cv::Mat& image, const FilterBank& bank,
                              const OrientationFieldOptions& options, int num_levels,
                              OrientationPyramid* pyramid) {
  if (pyramid->levels.empty() || pyramid->levels[0].width() != image.cols ||
      pyramid->levels[0].height() != image.rows) {
    throw MismatchError("orientation pyramid", "extending needs level 0 of the " +
                                                   std::to_string(image.cols) + "x" +
                                                   std::to_string(image.rows) + " image");
  }
  if (pyramid->num_levels() >= num_levels) return;
  cv::Mat grey = GreyImage(image);
  for (int l = 1; l < num_levels; ++l) {
    cv::Mat smaller;
    cv::pyrDown(grey, smaller);
    grey = smaller;
    if (l < pyramid->num_levels()) continue;
    const cv::Mat mask = CoarserMask(pyramid->levels.back().mask);
    pyramid->levels.push_back(ComputeOrientationField(grey, mask, bank, options));
  }
}

}  // namespace hair4d
