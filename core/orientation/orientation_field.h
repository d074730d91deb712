// Orientation fields and their pyramid (ALGORITHM.md §1; Luo et al., CVPR 2012).
//
// Conventions: θ in [0, π) radians is the strand direction from the image x
// axis toward +y (down). The field is stored doubled-angle and complex,
// O = F·e^{2iθ}, as two CV_32F planes (re, im), so orientations average and
// interpolate correctly; sample (re, im), never θ. F in [0, 1] is the filter
// response at the best orientation divided by its 95th percentile inside the
// hair mask, clamped to 1 (SmoothOrientationField below averages a field and gives F
// its own meaning). Outside the mask O = 0 and F = 0. Pixel (0,0) is the
// centre of the top-left pixel; level l of a pyramid has pixel x_l = x_0 / 2^l
// (cv::pyrDown: binomial 5×5 blur, keep even pixels).
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "core/orientation/filter_bank.h"

namespace hair4d {

struct OrientationFieldOptions {
  int num_levels = 3;                   // pyramid levels L (level 0 = input size); [1, 8]
  double confidence_percentile = 0.95;  // F is divided by this quantile inside the mask; (0, 1]
  // σ of SmoothOrientationField (F: kResponse) applied to every level, pixels; 0 = off,
  // else [0.5, 16]; docs/DEFAULTS.md.
  double smoothing_sigma_px = 0.5;

  // Throws OptionsError naming the field, its value and the rule.
  void Validate() const;
};

// One level of one view.
struct OrientationField {
  cv::Mat re;          // CV_32F, F·cos 2θ (0 outside the mask)
  cv::Mat im;          // CV_32F, F·sin 2θ (0 outside the mask)
  cv::Mat confidence;  // CV_32F, F in [0, 1] (0 outside the mask)
  cv::Mat theta;       // CV_32F, θ in [0, π) radians (also set outside the mask between
                       // a row's first and last mask pixels; 0 beyond them)
  cv::Mat mask;        // CV_8U, 255 = hair

  int width() const { return re.cols; }
  int height() const { return re.rows; }

  // Bilinear interpolation of (re, im) at sub-pixel (x, y). Returns false (and
  // leaves the outputs untouched) outside [0, width-1] × [0, height-1].
  bool Sample(double x, double y, float* re_out, float* im_out) const;
};

// What F means after SmoothOrientationField.
enum class SmoothedConfidence {
  // |Ō| divided by its confidence_percentile quantile over the mask, clamped to 1: the
  // filter's response, lowered where the window's orientations disagree.
  kResponse,
  // |G_σ ∗ O| / (G_σ ∗ |O|) in [0, 1]: how well the window's orientations agree,
  // whatever their contrast (the coherence of a structure tensor, for the doubled angle).
  kCoherence,
};

// The field averaged over its mask: Ō = (G_σ ∗ O) / (G_σ ∗ mask) at mask pixels
// (normalised convolution, so pixels at the mask's edge average only hair), then
// θ = ½ arg Ō and F as `confidence` says, O = F·e^{2iθ}. Averaging O, not θ, weights
// each pixel by its F and lets disagreeing orientations cancel. Outside the mask the
// field is copied. Throws OptionsError for sigma_px outside [0.5, 16] or a percentile
// outside (0, 1].
OrientationField SmoothOrientationField(
    const OrientationField& field, double sigma_px,
    SmoothedConfidence confidence = SmoothedConfidence::kResponse,
    double confidence_percentile = 0.95);

// Levels 0..L-1 of one view, level l at 1/2^l of the input resolution.
struct OrientationPyramid {
  std::vector<OrientationField> levels;

  int num_levels() const { return static_cast<int>(levels.size()); }
};

// Grey CV_32FC1 in [0, 1] from a CV_8U/CV_16U/CV_32F image with 1 or 3 (BGR)
// channels (CV_32F input is taken as already in [0, 1]). Throws MismatchError
// for other types.
cv::Mat GreyImage(const cv::Mat& image);

// Orientation field of one image at its own resolution. `image` as accepted by
// GreyImage; `mask` CV_8U of the same size (non-zero = hair) or empty for the
// whole image. Throws MismatchError on a mask of another size or type;
// options.num_levels is not used here.
OrientationField ComputeOrientationField(const cv::Mat& image, const cv::Mat& mask,
                                         const FilterBank& bank,
                                         const OrientationFieldOptions& options);

// Pyramid of options.num_levels fields: the grey image and the mask (as a
// float, kept where the blurred mask ≥ 0.5) go through cv::pyrDown, and the
// same bank runs at every level. Validates options.
OrientationPyramid ComputeOrientationPyramid(const cv::Mat& image, const cv::Mat& mask,
                                             const FilterBank& bank,
                                             const OrientationFieldOptions& options);

// Appends levels to `pyramid`, which holds levels 0..n−1 of `image` (n ≥ 1), until it
// has `num_levels`, as ComputeOrientationPyramid makes them: the grey image through
// cv::pyrDown, the mask from the last level's mask. Lets a coarser pyramid reuse a
// finer one's levels (support_maps.h). Throws MismatchError when `pyramid` is empty
// or its level 0 is not the image's size.
void ExtendOrientationPyramid(const cv::Mat& image, const FilterBank& bank,
                              const OrientationFieldOptions& options, int num_levels,
                              OrientationPyramid* pyramid);

}  // namespace hair4d
