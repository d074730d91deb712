#include "core/masks/mask_eval.h"

#include <opencv2/imgproc.hpp>
#include <string>

#include "core/util/error.h"

namespace hair4d {

void MaskEvalOptions::Validate() const {
  if (band_px < 0 || band_px > 32)
    throw OptionsError("MaskEvalOptions.band_px", std::to_string(band_px) + " is outside [0, 32]");
}

cv::Mat TriStateTruth(const cv::Mat& truth_mask, const MaskEvalOptions& options) {
  options.Validate();
  if (truth_mask.type() != CV_8U)
    throw MismatchError("ground-truth mask", "must be 8-bit single channel");
  cv::Mat hair = truth_mask != 0;
  cv::Mat not_hair = truth_mask == 0;
  if (options.band_px > 0) {
    const int d = 2 * options.band_px + 1;
    const cv::Mat disc = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(d, d));
    // Outside the image counts as both classes: the image border is no class boundary.
    cv::erode(hair, hair, disc, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(255));
    cv::erode(not_hair, not_hair, disc, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(255));
  }
  cv::Mat labels(truth_mask.size(), CV_8U, cv::Scalar(kTruthDoNotCare));
  labels.setTo(kTruthHair, hair);
  labels.setTo(kTruthNotHair, not_hair);
  return labels;
}

double MaskScores::FalsePositiveRate() const {
  return not_hair > 0 ? static_cast<double>(false_positive) / static_cast<double>(not_hair) : 0.0;
}
double MaskScores::FalseNegativeRate() const {
  return hair > 0 ? static_cast<double>(false_negative) / static_cast<double>(hair) : 0.0;
}
double MaskScores::Quality() const {
  const int64_t sum = true_positive + false_positive + false_negative;
  return sum > 0 ? static_cast<double>(true_positive) / static_cast<double>(sum) : 1.0;
}
double MaskScores::FalseShare() const {
  const int64_t estimated = true_positive + false_positive;
  return estimated > 0 ? static_cast<double>(false_positive) / static_cast<double>(estimated) : 0.0;
}

MaskScores& MaskScores::operator+=(const MaskScores& o) {
  hair += o.hair;
  not_hair += o.not_hair;
  do_not_care += o.do_not_care;
  true_positive += o.true_positive;
  false_positive += o.false_positive;
  false_negative += o.false_negative;
  return *this;
}

MaskScores EvaluateMask(const cv::Mat& estimate, const cv::Mat& truth_mask,
                        const MaskEvalOptions& options) {
  if (estimate.size() != truth_mask.size())
    throw MismatchError("mask", "estimate is " + std::to_string(estimate.cols) + "x" +
                                    std::to_string(estimate.rows) + ", ground truth is " +
                                    std::to_string(truth_mask.cols) + "x" +
                                    std::to_string(truth_mask.rows));
  if (estimate.type() != CV_8U)
    throw MismatchError("mask", "estimate must be 8-bit single channel");
  const cv::Mat labels = TriStateTruth(truth_mask, options);
  MaskScores s;
  for (int y = 0; y < labels.rows; ++y) {
    const uchar* l = labels.ptr<uchar>(y);
    const uchar* e = estimate.ptr<uchar>(y);
    for (int x = 0; x < labels.cols; ++x) {
      const bool est = e[x] != 0;
      if (l[x] == kTruthHair) {
        ++s.hair;
        if (est)
          ++s.true_positive;
        else
          ++s.false_negative;
      } else if (l[x] == kTruthNotHair) {
        ++s.not_hair;
        if (est) ++s.false_positive;
      } else {
        ++s.do_not_care;
      }
    }
  }
  return s;
}

}  // namespace hair4d
