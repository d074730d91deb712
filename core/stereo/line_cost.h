// Matching cost of a 3D line hypothesis at a reference hair pixel (ALGORITHM.md §10;
// after Nam et al., "Strand-accurate multi-view hair capture", CVPR 2019).
//
// A hypothesis is a point at depth z on the reference pixel's ray (z along the optical
// axis, metres) and a unit tangent t (in the reference camera's frame; sign irrelevant).
// The line X0 + λt projects into the reference along a 2D direction u; the cost samples it
// at the reference pixels x_k = p + k·s·u, k = −K..K (s = sample_spacing_px), at the 3D
// points where the rays of x_k meet the line, so the reference samples lie on one strand's
// image and each 3D sample is the strand point that pixel sees. With width_samples 3 the
// pixels x_k ± s·u⊥ are sampled too, at x_k's depth. Per source view j:
//   photometric  (1 − ZNCC(I_r(x), I_j(π_j(X)))) / 2 over all samples, in [0, 1]; 1 when
//                either side's grey variance is below min_variance;
//   geometric    mean over k of (1 − F_j cos 2(θ_j(π_j X_k) − α_k)) / 2, in [0, 1]: α_k the
//                direction of the projected line at X_k (from π_j X_{k−1}, π_j X_{k+1}),
//                O_j = F_j e^{2iθ_j} the level-0 field sampled bilinearly (so F weights
//                the term), 1 off j's mask (nearest pixel);
//   c_j = (1 − w)·geometric + w·photometric, w = photometric_weight.
// A view sees the hypothesis when every sample projects in front of it and inside its image.
// The cost is the mean of the views_kept lowest c_j, views that do not see it counting 1;
// a hypothesis no source view sees, or whose line runs along the reference ray, or leaves
// the reference image, costs 1 with views_seen 0. Grey images in [0, 1] (GreyImage); pixel
// (0, 0) is the centre of the top-left pixel; distortion is applied in every projection.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "core/geometry/camera.h"
#include "core/orientation/orientation_field.h"

namespace hair4d {

struct LineCostOptions {
  std::vector<int> source_views;    // views matched with the reference; empty = all others
  int half_samples = 5;             // K: 2K + 1 samples along the line; [1, 32]
  double sample_spacing_px = 1.0;   // s: reference pixels between samples; (0, 4]
  int width_samples = 1;            // samples across the line: 1 or 3
  double photometric_weight = 0.5;  // w of c_j; [0, 1]
  int views_kept = 2;               // best source views averaged; [1, 16], capped at their number
  double min_variance = 1e-5;       // least grey variance of a textured sample set; [0, 1]

  // Throws OptionsError naming the field, its value and the rule.
  void Validate() const;
};

struct LineCostValue {
  float cost = 1.0f;   // [0, 1]
  int views_seen = 0;  // source views that see every sample
};

class LineCost {
 public:
  // `greys[i]`: camera i's grey image (CV_32F, GreyImage); `fields[i]`: its level-0
  // orientation field (the mask comes from it). Keeps shallow copies of the maps. Throws
  // OptionsError (options) and MismatchError (counts, sizes, indices).
  LineCost(const std::vector<Camera>& cameras, const std::vector<cv::Mat>& greys,
           const std::vector<OrientationField>& fields, int reference,
           const LineCostOptions& options);

  // Cost of the line through the point at `depth_m` on the ray of reference `pixel`, with
  // unit tangent `tangent_in_cam` (reference camera frame). Thread-safe.
  LineCostValue Cost(const Eigen::Vector2d& pixel, double depth_m,
                     const Eigen::Vector3d& tangent_in_cam) const;

  const Camera& reference() const { return cameras_[reference_]; }
  const std::vector<int>& source_views() const { return sources_; }

 private:
  struct Source {
    Eigen::Matrix3d R;  // source_from_reference
    Eigen::Vector3d t;
  };
  // Undistorted normalised coordinates of a reference pixel (bilinear in rays_).
  Eigen::Vector2d Ray(const Eigen::Vector2d& pixel) const;

  std::vector<Camera> cameras_;
  std::vector<cv::Mat> greys_;
  std::vector<OrientationField> fields_;
  int reference_ = 0;
  LineCostOptions options_;
  std::vector<int> sources_;
  std::vector<Source> transforms_;  // per entry of sources_
  cv::Mat rays_;                    // CV_32FC2: the reference's normalised coordinates
};

// The unit tangent (reference camera frame) of a line through the point at `depth_m` on
// the ray of `pixel`, lying in the plane of that ray and the image line through the pixel
// at orientation `theta_rad` (ALGORITHM.md §10): t = cos φ·a + sin φ·b, a the image
// direction lifted to depth_m and made orthogonal to b, b the unit ray direction, φ =
// `phi_rad` in (−π/2, π/2).
Eigen::Vector3d LineTangentInCam(const Camera& camera, const Eigen::Vector2d& pixel,
                                 double theta_rad, double depth_m, double phi_rad);

}  // namespace hair4d
