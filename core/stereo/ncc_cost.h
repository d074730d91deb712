// Colour baseline data term: a plane-sweep normalised cross-correlation cost
// (fronto-parallel to the reference view; Collins 1996, "A space-sweep approach
// to true multi-image matching"), for comparison with the orientation cost
// (ALGORITHM.md §9). For each label k, each adjacent view j is warped into the
// reference through the plane z = z_k (depth along the reference optical axis,
// metres; bilinear on the grey image), and
//
//   c_j(p,k) = clamp((1 − NCC_{(2r+1)²}(I_r, I_j∘warp_k)(p)) / 2, 0, 1)
//
// with window means from box filters (reflect-101 border). A window whose
// centre sample falls outside view j or j's mask, or whose reference or warped
// grey variance is below min_variance, costs 1. C(p,k) is the mean of the
// `views_kept` lowest c_j. Pixels outside the reference mask cost 0 and are
// invalid in MatchingCost::valid. Output and conventions as ComputeOrientationCost.
// With a `band`, only entries inside each pixel's band are computed; the rest
// cost 1 (as the orientation cost charges T_d there). Per label, only the box of
// the pixels that need it (grown by r) is warped and filtered, so the time
// follows the hair's extent and the band, not the image size.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "core/geometry/camera.h"
#include "core/stereo/depth_labels.h"
#include "core/stereo/orientation_cost.h"

namespace hair4d {

struct NccCostOptions {
  std::vector<int> adjacent_views;  // views matched with the reference; empty = all others
  int window_radius_px = 4;         // r: (2r+1)² window; [1, 15]; docs/DEFAULTS.md
  double min_variance = 1e-5;       // least grey variance (grey in [0, 1]) of a textured
                                    // window; [0, 1]
  int views_kept = 2;               // best adjacent views per (p, k); [1, 16], capped at the
                                    // number of adjacent views
  int num_threads = 2;              // worker threads over labels; [1, 64]

  // Throws OptionsError naming the field, its value and the rule.
  void Validate() const;
};

// `images[i]`: camera i's image (CV_8U/16U/32F, 1 or 3 channels, see GreyImage);
// `masks[i]`: CV_8U, non-zero = hair, or empty for the whole image (`masks`
// may also be empty). Throws MismatchError on mismatched counts or sizes.
MatchingCost ComputeNccCost(const std::vector<Camera>& cameras, const std::vector<cv::Mat>& images,
                            const std::vector<cv::Mat>& masks, int reference,
                            const DepthLabels& labels, const NccCostOptions& options,
                            const LabelBand& band = LabelBand());

}  // namespace hair4d
