// Structure-aware cost aggregation (ALGORITHM.md §4): the guided filter of He,
// Sun and Tang ("Guided Image Filtering", ECCV 2010 / PAMI 2013) applied to
// every cost slice as in Rhemann et al. ("Fast Cost-Volume Filtering", CVPR
// 2011), with the 2-channel guide G = (Re O_r, Im O_r):
//
//   μ = mean G,  Σ = mean(G Gᵀ) − μμᵀ,  p̄ = mean C,  cov = mean(G C) − μ p̄,
//   a = (Σ + εI)⁻¹ cov,  b = p̄ − aᵀμ,  C̃ = mean(a)ᵀ G + mean(b),
//
// means over the (2r+1)² box around each pixel restricted to mask pixels
// inside the image (box sums divided by the box's mask count, so background
// does not bleed in). μ, Σ and (Σ + εI)⁻¹ are computed once; each slice then
// costs six box filters (cv::boxFilter, O(1) per pixel whatever r), slices
// split over threads. Pixels whose box holds no mask pixel, and every pixel
// outside the mask, keep their input cost.
//
// kBox: C̃ = mean C over the same masked box (ablation); kNone: unchanged.
#pragma once

#include <opencv2/core.hpp>

#include "core/stereo/cost_volume.h"
#include "core/stereo/label_band.h"

namespace hair4d {

enum class AggregationMethod { kGuided, kBox, kNone };

struct AggregationOptions {
  // Filter applied to each slice; none by default (docs/DEFAULTS.md).
  AggregationMethod method = AggregationMethod::kNone;
  int radius_px = 3;      // r, box half-size: (2r+1)² pixels; [1, 64]; docs/DEFAULTS.md
  double epsilon = 1e-3;  // ε, guided-filter regulariser (guide units: |O| ≤ 1); (0, 10]
  int num_threads = 2;    // worker threads over labels; [1, 64]

  // Throws OptionsError naming the field, its value and the rule.
  void Validate() const;
};

// Filters every slice of `cost` in place. `guide_re`, `guide_im`: CV_32F, the
// reference orientation field's level 0 (not used by kBox / kNone); `mask`:
// CV_8U, non-zero = valid, or empty for every pixel. Throws MismatchError when
// sizes or types do not match the volume.
// With a non-empty `band` (per-pixel label range) slice k is filtered only over
// the rectangles, one per strip of rows, that hold the mask pixels whose band
// holds k (each padded by the two box passes' reach, so the values there equal
// the whole-slice filter); other entries are left as they are. The filter still
// reads every cost inside its box, in band or not (the caller fills what it did
// not compute, e.g. with T_d).
void AggregateCost(const cv::Mat& guide_re, const cv::Mat& guide_im, const cv::Mat& mask,
                   const AggregationOptions& options, CostVolume* cost,
                   const LabelBand& band = LabelBand());

}  // namespace hair4d
