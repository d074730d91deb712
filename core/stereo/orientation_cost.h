// Orientation data term of the per-frame stereo (ALGORITHM.md §3; Luo et al.,
// "Multi-View Hair Capture using Orientation Fields", CVPR 2012):
//
//   C(p,k) = Σ_{j kept} w_rj(p) c_j(p,k) / Σ_{j kept} w_rj(p),
//   c_j(p,k) = Σ_l λ_l min(|O_r^l(p) − ρ_rj O_j^l(x_j(p,k)/2^l)|, T_d) / Σ_l λ_l,
//
// with x_j(p,k) the projection into view j of the reference pixel p back-
// projected to depth z_k (depth = z along the reference optical axis, metres;
// pixel centres at integers; level l samples at x/2^l, as cv::pyrDown). O is
// sampled bilinearly in (re, im). A sample outside view j, behind it, or
// outside j's level-0 mask (nearest pixel) costs c_j = T_d. Occlusion: per
// (p, k) only the `views_kept` adjacent views with the lowest c_j count.
//
// Roll compensation ρ_rj = e^{−2iψ_rj}. ψ_rj is the angle by which image
// orientations in view j are rotated relative to view r for strands parallel
// to r's image plane near the middle of the depth range: the reference image
// axes (θ = 0 and θ = π/2) are turned into 3D directions at the point of r's
// principal ray at the middle label's depth, projected into view j, and the
// two measured rotations are averaged in doubled angle (CameraRoll). It is
// exact for a pure rotation about the optical axes and a first-order
// correction otherwise.
//
// With plane_jacobian (the default) ρ is per (p, k, j) instead: the strand is
// taken to lie in the reference's fronto-parallel plane at z_k, its 3D tangent
// is R_rᵀ(cos θ_r/f_x, sin θ_r/f_y, 0) (θ_r the level-0 reference orientation),
// and the Jacobian of the projection into j at X(p, k) maps it to the predicted
// orientation θ'_j; ρ = e^{−2i(θ'_j − θ_r)}. Lens distortion is ignored in that
// Jacobian (not in the sample positions).
//
// Pair weight w_rj(p) = exp(−α_rj²/2σ²) · (η + sin²(θ_r(p) − φ_epi,j(p))): α_rj
// the angle between the optical axes, θ_r the level-0 reference orientation
// and φ_epi,j(p) the direction of the epipolar line of pair (r, j) through p
// (orientation matching cannot tell depths apart along strands that follow
// the epipolar line).
//
// Pixels outside the reference mask get cost 0 at every label and are
// invalid in MatchingCost::valid; aggregation and the MRF ignore them.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "core/geometry/camera.h"
#include "core/orientation/orientation_field.h"
#include "core/stereo/cost_volume.h"
#include "core/stereo/depth_labels.h"
#include "core/stereo/label_band.h"

namespace hair4d {

// A cost volume over the reference view's level-0 pixel grid and its mask.
struct MatchingCost {
  CostVolume volume;
  cv::Mat valid;  // CV_8U, 255 where the cost is meaningful (the reference mask)
};

struct OrientationCostOptions {
  std::vector<int> adjacent_views;  // views matched with the reference; empty = all others
  std::vector<double> level_weights{1, 1, 1};  // λ_l for pyramid levels 0..; each ≥ 0, sum > 0,
                                               // size ≤ the pyramids' level count
  double truncation = 1.0;            // T_d, cap of one sample's |ΔO| (|ΔO| ≤ 2); (0, 2]
  double axis_angle_sigma_rad = 0.6;  // σ of the optical-axis-angle falloff, radians; (0, π]
  // η of the epipolar-transversality factor; [0, 10] (ALGORITHM.md: 0.1); docs/DEFAULTS.md.
  double epipolar_eta = 1.0;
  bool epipolar_weighting = true;  // false: transversality factor 1 (ablation)
  bool roll_compensation = true;   // false: ρ_rj = 1 (ablation)
  // true: ρ per (p, k, j) from the Jacobian of the homography of the fronto-parallel
  // plane at z_k (see above), overriding roll_compensation; false: one roll per pair.
  bool plane_jacobian = true;
  int views_kept = 2;   // best adjacent views per (p, k); [1, 16], capped at
                        // the number of adjacent views
  int num_threads = 2;  // worker threads over rows; [1, 64]

  // Throws OptionsError naming the field, its value and the rule.
  void Validate() const;
};

// Cost volume of `reference` against its adjacent views. `pyramids[i]` is the
// orientation pyramid of `cameras[i]` (level 0 at the camera's resolution).
// Throws MismatchError on mismatched counts, sizes or indices, or when a
// pyramid has fewer levels than options.level_weights.
// With a non-empty `band` only the labels inside each pixel's band are computed
// (the work scales with the band); every other entry of the volume is T_d.
MatchingCost ComputeOrientationCost(const std::vector<Camera>& cameras,
                                    const std::vector<OrientationPyramid>& pyramids, int reference,
                                    const DepthLabels& labels,
                                    const OrientationCostOptions& options,
                                    const LabelBand& band = LabelBand());

// The per-view term c_j(p, z) above for single (pixel, depth) queries of one pair
// (reference r, view j), as ComputeOrientationCost evaluates it (same sampling, mask
// rule, level weights, truncation and plane-Jacobian ρ). Without plane_jacobian the roll
// ψ_rj is taken at the query depth (ComputeOrientationCost: at the middle label). Used by
// the clean-up's view-support test (view_support.h). Keeps pointers to its arguments.
class PairOrientationCost {
 public:
  // Throws OptionsError (options) / MismatchError (pyramid levels or sizes).
  PairOrientationCost(const Camera& reference, const OrientationPyramid& reference_pyramid,
                      const Camera& view, const OrientationPyramid& view_pyramid,
                      const OrientationCostOptions& options);

  // c_j in [0, T_d] for reference pixel `pixel` at depth `depth_m` (z, metres);
  // nullopt where the point is behind view j, outside its image or off its level-0
  // mask (nearest pixel) — where the cost volume charges T_d.
  std::optional<double> Cost(const Eigen::Vector2d& pixel, double depth_m) const;

 private:
  const Camera* reference_;
  const OrientationPyramid* reference_pyramid_;
  const Camera* view_;
  const OrientationPyramid* view_pyramid_;
  OrientationCostOptions options_;
  std::vector<double> level_weight_;  // normalised to sum 1
};

// ψ_rj in radians, in (−π/2, π/2] (see above), evaluated around the point of
// the reference principal ray at depth_m. Orientations θ_j ≈ θ_r + ψ_rj.
double CameraRoll(const Camera& reference, const Camera& other, double depth_m);

// Angle between two cameras' optical axes, radians in [0, π].
double OpticalAxisAngle(const Camera& a, const Camera& b);

}  // namespace hair4d
