// A thin-plate spline R³ → R³ (Bookstein, "Principal Warps: Thin-Plate Splines
// and the Decomposition of Deformations", PAMI 1989; in 3D as in Sinthanayothin
// et al., "Tooth Alignment of the Dental Cast Using 3D Thin Plate Spline", seed
// 004): a dense warp of space from sparse correspondences c_i → v_i,
//   f(x) = Σ_i w_i φ(|x − c_i|) + A x + b,
// with the kernel φ(r) = r, the fundamental solution of the biharmonic
// equation in three dimensions (Δ²φ ∝ δ; r² log r is the two-dimensional one),
// so f minimises the bending energy ∫ Σ |∂²f|² among the warps that meet the
// correspondences. The weights and the affine part solve
//   [K − λI  P] [W]   [V]
//   [Pᵀ      0] [a] = [0],   K_ij = |c_i − c_j|, P_i = [c_iᵀ 1],
// a (N+4)² dense system (Eigen, LU with partial pivoting). λ = 0 interpolates
// the targets exactly; λ > 0 minimises Σ|f(c_i) − v_i|² + λ·E instead, E =
// −tr(WᵀKW) ∝ the bending energy (Wahba 1990, "Spline Models for Observational
// Data"; the sign because K of φ = r is conditionally negative definite, so the
// smoothing enters as −λI), and an affine map is reproduced exactly for any λ
// (its W is zero). Above `max_control_points` the
// correspondences are subsampled deterministically (evenly in input order),
// bounding the O(N³) solve. Units are the caller's (metres in hair4d); compute
// only, no I/O.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace hair4d {

struct ThinPlateSplineOptions {
  // Smoothing λ added to the kernel's diagonal, in the units of φ (the points' units, metres);
  // 0 interpolates; >= 0.
  double regularisation = 0.0;
  // Correspondences kept for the solve, evenly spaced in input order above this; [4, 4000].
  int max_control_points = 600;

  // Throws OptionsError naming the field, value and rule.
  void Validate() const;
};

struct ThinPlateSplineSummary {
  bool fitted = false;      // false: too few or coplanar points, or a singular system
  std::string failure;      // why not, when not fitted
  int correspondences = 0;  // given
  int control_points = 0;   // used in the solve (after subsampling)
  double seconds = 0.0;     // fitting time
};

class ThinPlateSpline {
 public:
  // Fits the spline that takes `sources` to `targets` (same size). Fewer than 4 points,
  // points on one plane or line, or a singular system leave it unfitted
  // (summary().fitted false); an unfitted spline is the identity warp. Throws
  // OptionsError for invalid options or sources and targets of different sizes.
  ThinPlateSpline(const std::vector<Eigen::Vector3d>& sources,
                  const std::vector<Eigen::Vector3d>& targets,
                  const ThinPlateSplineOptions& options);

  bool fitted() const { return summary_.fitted; }
  const ThinPlateSplineSummary& summary() const { return summary_; }
  // The control points used (the sources after subsampling).
  const std::vector<Eigen::Vector3d>& control_points() const { return controls_; }

  // f(x); x itself when not fitted.
  Eigen::Vector3d Evaluate(const Eigen::Vector3d& x) const;
  // The displacement f(x) − x.
  Eigen::Vector3d Displacement(const Eigen::Vector3d& x) const { return Evaluate(x) - x; }
  // Bending energy ∝ −Σ_ij w_i·w_j φ(|c_i − c_j|) = −tr(WᵀKW), >= 0 (0 for an affine map).
  double BendingEnergy() const;

 private:
  std::vector<Eigen::Vector3d> controls_;
  std::vector<Eigen::Vector3d> normalised_;  // (control − centre_) / scale_
  Eigen::Vector3d centre_ = Eigen::Vector3d::Zero();
  double scale_ = 1.0;
  Eigen::Matrix<double, Eigen::Dynamic, 3> weights_;  // W, one row per control point
  Eigen::Matrix3d linear_ = Eigen::Matrix3d::Zero();  // affine part of the displacement,
  Eigen::Vector3d offset_ = Eigen::Vector3d::Zero();  // in normalised coordinates
  ThinPlateSplineSummary summary_;
};

}  // namespace hair4d
