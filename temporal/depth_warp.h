// Label propagation, the prediction half (ALGORITHM.md §8.1): frame t's depth
// in the reference view predicted from frame t−1's depth map of the same view,
// warped by dense optical flow of the reference images (Farnebäck, "Two-Frame
// Motion Estimation Based on Polynomial Expansion", SCIA 2003; OpenCV video).
//
// Why the warped depth, not the tracked template rendered into the view: it
// needs only what the per-frame core wrote for t−1 (its depth map on disk and
// the capture), so a resumed run predicts bit-identically without the tracker's
// state, and it covers every pixel the previous depth covered, where the
// template covers its (cleaned, remeshed) hair region only.
//
// For pixel p of frame t, the flow from t to t−1 gives q = p + f(p); the
// predicted depth is the bilinear mean (weights renormalised) of the valid
// previous depths among the four pixels around q, and [near, far] their range (depth = z along the
// reference optical axis, metres). Holes are then filled from valid 8-neighbours (mean depth, union
// of the intervals), `fill_iterations` rings deep. Pixels still without a depth are NaN:
// core/stereo searches the full label range there. Compute only: no I/O.
#pragma once

#include <opencv2/core.hpp>

#include "core/stereo/label_band.h"

namespace hair4d {

struct DepthWarpOptions {
  bool use_flow = true;     // false: previous depth at the same pixel (no motion compensation)
  int fill_iterations = 4;  // hole-filling rings, pixels; [0, 64]
  // Farnebäck flow parameters (OpenCV names); pyramid scale (0, 1), levels [1, 8],
  // window [3, 63] px, iterations [1, 20].
  double flow_pyramid_scale = 0.5;
  int flow_levels = 3;
  int flow_window_px = 15;
  int flow_iterations = 3;
  // The flow is computed on the images taken `flow_level` cv::pyrDown steps down, and
  // its vectors scaled back up (bilinear, ×2^level); 0 = at the images' resolution;
  // [0, 3]; docs/DEFAULTS.md.
  int flow_level = 1;

  // Throws OptionsError naming the field, its value and the rule.
  void Validate() const;
};

// Prediction of frame t from `previous_depth_m` (CV_32F, NaN = none) of frame
// t−1 and the reference images of t−1 and t (CV_8UC3 or CV_8U, same size).
// Throws MismatchError when sizes or types do not fit.
DepthPrediction WarpDepthPrediction(const cv::Mat& previous_depth_m, const cv::Mat& previous_image,
                                    const cv::Mat& image, const DepthWarpOptions& options);

}  // namespace hair4d
