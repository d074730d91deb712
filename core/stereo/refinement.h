// Sub-pixel refinement and clean-up of an MRF labelling (ALGORITHM.md §6).
//
// 1. Per pixel, a parabola through the cost at k−1, k, k+1 (k the MRF label) gives
//    the data estimate k + δ, δ ∈ [−½, ½], and the curvature a = C(k−1) − 2C(k) +
//    C(k+1) (cost units per label²) as its confidence.
// 2. A few Jacobi sweeps blend the data estimate with the orientation-weighted
//    mean of the 4-neighbours, each weighted by the curvature, in the manner of
//    Beeler, Bickel, Beardsley, Sumner, Gross, "High-Quality Single-Shot Capture of
//    Facial Geometry" (SIGGRAPH 2010):
//      f(p) ← (a_p·(k_p + δ_p) + β Σ_q w_pq f(q)) / (a_p + β Σ_q w_pq),
//    where q runs over valid neighbours whose integer label is within τ of k_p.
// 3. Fractional labels become depth through DepthLabels::Depth; pixels whose cost
//    is high, whose curvature is tiny, or that sit in tiny connected components are
//    dropped, and so are those whose cost minimum is not distinct: another label more
//    than a few labels away costs less than min_margin more (a margin, or ratio, test
//    as in Hirschmüller & Scharstein's confidence measures).
//
// Conventions: label maps are CV_32S (integer) or CV_32F (fractional, NaN invalid);
// depth is z along the optical axis in metres, NaN invalid; pixel (x, y) is the
// centre of column x, row y. Compute functions only: no I/O.
#pragma once

#include <opencv2/core.hpp>
#include <optional>

#include "core/geometry/camera.h"
#include "core/stereo/cost_volume.h"
#include "core/stereo/depth_labels.h"
#include "core/stereo/depth_map.h"
#include "core/stereo/mrf.h"

namespace hair4d {

struct RefinementOptions {
  // Jacobi sweeps of the neighbour blending; >= 0 (0: parabola only).
  int smoothing_iterations = 3;
  // β, weight of the neighbour mean against the curvature, cost units per label²; >= 0.
  double smoothing_weight = 0.2;
  // τ: neighbours whose integer labels differ by more are not blended, labels; >= 0.
  int max_label_jump = 4;
  // Labels on each side of k_p left out of the runner-up cost of RefinedLabels::margin,
  // labels; >= 1.
  int margin_exclusion_labels = 4;

  // Throws OptionsError naming the field, its value and the rule.
  void Validate() const;
};

struct RefinedLabels {
  cv::Mat labels;     // CV_32F fractional labels after blending, NaN outside the mask
  cv::Mat curvature;  // CV_32F parabola curvature a >= 0 (0 at range ends, non-minima)
  cv::Mat cost;       // CV_32F cost C(p, k_p) at the integer label
  // CV_32F distinctiveness min_{|k − k_p| > exclusion} C(p, k) − C(p, k_p), cost units
  // (negative where the MRF chose a label that is not the pixel's own best; +inf when no
  // label lies outside the exclusion), NaN outside the mask.
  cv::Mat margin;
};

// Parabola fit and blending. `labels` CV_32S from SolveMrf (kInvalidLabel pixels
// are skipped); `valid_mask` CV_8U (empty = all valid); `weights` the MRF's edge
// weights (empty maps = 1). Throws OptionsError / MismatchError.
RefinedLabels RefineLabels(const RefinementOptions& options, const CostVolume& cost,
                           const cv::Mat& labels, const cv::Mat& valid_mask,
                           const EdgeWeights& weights);

struct CleanupOptions {
  // Drop pixels whose cost C(p, k_p) exceeds this, cost units; > 0; nullopt = keep all.
  std::optional<double> max_cost = 0.8;
  // Drop pixels whose curvature is below this, cost units per label²; >= 0.
  double min_curvature = 1e-3;
  // Drop pixels whose RefinedLabels::margin is below this (a second, distant depth fits
  // about as well: layer ambiguity), cost units; nullopt = keep all (and an empty margin
  // map is not checked).
  std::optional<double> min_margin;
  // Curvature at which confidence reaches 1 (confidence = min(1, a / this)); > 0.
  double full_confidence_curvature = 0.5;
  // Drop 4-connected components smaller than this, pixels; >= 1 (1 keeps all).
  int min_component_pixels = 50;
  // Neighbours belong to one component when their fractional labels differ by at
  // most this, labels; > 0.
  double component_max_label_jump = 2.0;

  void Validate() const;
};

struct CleanupSummary {
  int input_pixels = 0;       // pixels with a refined label
  int dropped_cost = 0;       // cost above max_cost
  int dropped_curvature = 0;  // curvature below min_curvature
  int dropped_margin = 0;     // margin below min_margin
  int dropped_component = 0;  // in a component below min_component_pixels
  int valid_pixels = 0;       // pixels left with a depth
};

// Depth and confidence from refined labels, then the clean-up. `camera` must have
// the refined maps' size.
DepthMap MakeDepthMap(const CleanupOptions& options, const RefinedLabels& refined,
                      const DepthLabels& depth_labels, const Camera& camera,
                      CleanupSummary* summary = nullptr);

}  // namespace hair4d
