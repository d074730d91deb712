// Tri-state evaluation of a hair mask against a ground-truth mask, after Ross,
// "Evaluation and Improvement of Region-based Motion Segmentation" (VMV 2003):
// the truth is split into hair H, not hair B, and a do-not-care band U along
// the boundary where a pixel's class is not unique (partly covered pixels,
// single strands). H and B are each eroded by a disc of radius `band_px`; what
// neither keeps is U, a band about 2 * band_px pixels wide. Pixels of U are not
// scored. With A the estimated hair:
//
//   true positives   c  = |H ∩ A|
//   false positives  e+ = |B ∩ A|      false-positive rate = e+ / |B|
//   false negatives  e- = |H \ A|      false-negative rate = e- / |H|
//   quality          q  = c / (c + e+ + e-)      (Ross' measure, in [0, 1])
//   false share      e+ / (c + e+)     share of the estimated (scored) hair that is not hair
//
// Masks are CV_8U, non-zero = hair. Compute only.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>

namespace hair4d {

struct MaskEvalOptions {
  int band_px = 2;  // do-not-care band: pixels within this distance of the other class; [0, 32]
  void Validate() const;  // OptionsError naming the field
};

// CV_8U labels of the truth: kTruthHair, kTruthNotHair or kTruthDoNotCare.
constexpr uint8_t kTruthNotHair = 0;
constexpr uint8_t kTruthHair = 1;
constexpr uint8_t kTruthDoNotCare = 2;
cv::Mat TriStateTruth(const cv::Mat& truth_mask, const MaskEvalOptions& options);

struct MaskScores {
  int64_t hair = 0;            // |H|
  int64_t not_hair = 0;        // |B|
  int64_t do_not_care = 0;     // |U|
  int64_t true_positive = 0;   // c
  int64_t false_positive = 0;  // e+
  int64_t false_negative = 0;  // e-

  double FalsePositiveRate() const;  // e+ / |B|, 0 when B is empty
  double FalseNegativeRate() const;  // e- / |H|, 0 when H is empty
  double Quality() const;            // c / (c + e+ + e-), 1 when the sum is 0
  double FalseShare() const;         // e+ / (c + e+), 0 when nothing was estimated
  MaskScores& operator+=(const MaskScores& other);
};

// Scores `estimate` against `truth_mask` (same size, CV_8U). MismatchError on size.
MaskScores EvaluateMask(const cv::Mat& estimate, const cv::Mat& truth_mask,
                        const MaskEvalOptions& options);

}  // namespace hair4d
