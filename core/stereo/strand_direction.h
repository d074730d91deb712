// 3D strand directions of a depth map from the views' 2D orientation fields (ALGORITHM.md
// §8.5; the tangent as the intersection of the planes that each view's image line spans,
// Luo et al., CVPR 2012, §5).
//
// At the point X of a reference pixel with a depth, every view v (the reference included)
// whose mask holds π_v(X) (nearest pixel) and whose confidence there is at least
// min_confidence gives the plane through its centre that holds the image line through
// π_v(X) at θ_v: its unit normal n_v (world frame). The tangent t is the unit vector closest
// to lying in every plane: the eigenvector of the smallest eigenvalue λ₁ of
// M = Σ_v F_v n_v n_vᵀ (F_v = |O_v|, the field sampled bilinearly at π_v(X)). With three
// or more planes and the reference's among them, a view that sees another strand there is
// dropped first: each candidate tangent (the reference's plane met with one other view's) is
// scored by Σ F_k min(|n_k·t|, sin max_residual_deg) over the remaining views, and a view
// further than max_residual_deg off the best candidate is left out of M (at least the
// reference and the candidate's view stay).
// Confidence (λ₂ − λ₁) / (λ₁ + λ₂ + λ₃) · 2, in [0, 1]: 1 for two equally sure planes at right
// angles, 0 for parallel planes. Pixels with fewer than two planes, or with a confidence
// below min_direction_confidence, get no direction. Directions are unit vectors in the world
// frame with sign arbitrary; NaN where there is none. Compute only; deterministic whatever
// the thread count.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "core/geometry/camera.h"
#include "core/orientation/orientation_field.h"

namespace hair4d {

struct StrandDirectionOptions {
  double min_confidence = 0.05;  // least field confidence F of a view at the point; [0, 1)
  double max_residual_deg = 20;  // a view further off the best candidate is dropped; (0, 90]
  double min_direction_confidence = 0.05;  // least confidence of a kept direction; [0, 1)
  int num_threads = 2;                     // worker threads over rows; [1, 64]

  // Throws OptionsError naming the field, its value and the rule.
  void Validate() const;
};

struct StrandDirectionMap {
  cv::Mat direction;   // CV_32FC3, unit world-frame tangent, NaN where none
  cv::Mat confidence;  // CV_32F in [0, 1], 0 where none
};

struct StrandDirectionSummary {
  int depth_pixels = 0;         // reference pixels with a depth
  int direction_pixels = 0;     // of those, pixels given a direction
  int too_few_views = 0;        // fewer than two views' planes at the point
  int low_confidence = 0;       // planes too close to parallel (or too unsure)
  int dropped_view_pixels = 0;  // pixels where a view was dropped as off the tangent
};

// `fields[i]`: camera i's orientation field at the camera's resolution (its mask is the
// view's mask); `depth_m`: the reference's depth map (CV_32F, NaN = none). Throws
// OptionsError (options) and MismatchError (counts, sizes, reference index).
StrandDirectionMap EstimateStrandDirections(const std::vector<Camera>& cameras,
                                            const std::vector<OrientationField>& fields,
                                            int reference, const cv::Mat& depth_m,
                                            const StrandDirectionOptions& options,
                                            StrandDirectionSummary* summary = nullptr);

}  // namespace hair4d
