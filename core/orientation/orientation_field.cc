#include "core/orientation/orientation_field.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>

#include "core/util/error.h"

namespace hair4d {
namespace {

void Require(bool ok, const std::string& field, double value, const std::string& rule) {
  RequireOption(ok, "OrientationFieldOptions", field, value, rule);
}

// CV_8U mask of the image size, 255 = hair; all hair when `mask` is empty.
cv::Mat HairMask(const cv::Mat& mask, const cv::Size& size) {
  if (mask.empty()) return cv::Mat(size, CV_8U, cv::Scalar(255));
  if (mask.size() != size || mask.type() != CV_8UC1) {
    throw MismatchError("orientation mask", "expected CV_8UC1 " + std::to_string(size.width) +
                                                "x" + std::to_string(size.height) + ", got " +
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
}

bool OrientationField::Sample(double x, double y, float* re_out, float* im_out) const {
  if (!(x >= 0 && y >= 0 && x <= width() - 1 && y <= height() - 1)) return false;
  const int x0 = std::min(static_cast<int>(x), std::max(width() - 2, 0));
  const int y0 = std::min(static_cast<int>(y), std::max(height() - 2, 0));
  const int x1 = std::min(x0 + 1, width() - 1), y1 = std::min(y0 + 1, height() - 1);
  const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
  const float w00 = (1 - fx) * (1 - fy), w01 = fx * (1 - fy), w10 = (1 - fx) * fy,
              w11 = fx * fy;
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
  std::vector<float> inside;
  inside.reserve(static_cast<size_t>(cv::countNonZero(field.mask)));
  for (int y = 0; y < h; ++y) {
    const float* best = response.best.ptr<float>(y);
    const uchar* m = field.mask.ptr<uchar>(y);
    for (int x = 0; x < w; ++x) {
      if (m[x]) inside.push_back(best[x]);
    }
  }
  float scale = 0.0f;
  if (!inside.empty()) {
    const size_t k = std::min(inside.size() - 1,
                              static_cast<size_t>(options.confidence_percentile *
                                                  static_cast<double>(inside.size() - 1) + 0.5));
    std::nth_element(inside.begin(), inside.begin() + k, inside.end());
    if (inside[k] > 0) scale = 1.0f / inside[k];
  }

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
    throw MismatchError("orientation pyramid",
                        "extending needs level 0 of the " + std::to_string(image.cols) + "x" +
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
