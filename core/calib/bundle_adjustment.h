// Bundle adjustment of a camera rig and the board poses it saw: Levenberg-
// Marquardt (Ceres) on the reprojection error of every observed board corner,
// under a robust loss. B. Triggs et al., "Bundle adjustment — a modern
// synthesis", 2000.
//
// Unknowns: every camera's intrinsics (fx, fy, cx, cy; optionally distortion),
// every camera's cam_from_world except the reference camera's (held fixed: it
// fixes the world frame; the board's known square size fixes the scale), and
// every board pose world_from_board. Rotations are angle-axis internally.
// Pixels and distortion as in core/geometry/camera.h; metres.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "core/calib/intrinsics.h"
#include "core/geometry/camera.h"

namespace hair4d::calib {

enum class RobustLoss {
  kNone,    // plain least squares
  kHuber,   // quadratic below the scale, linear above
  kCauchy,  // log(1 + (r/s)^2): stronger down-weighting of outliers
};

std::string RobustLossName(RobustLoss loss);  // "none", "huber", "cauchy"

struct BundleAdjustmentOptions {
  // Distortion coefficients that are refined; the others keep their values.
  DistortionModel distortion = DistortionModel::kNone;
  bool refine_intrinsics = true;  // false: fx, fy, cx, cy and distortion fixed
  RobustLoss loss = RobustLoss::kHuber;
  double loss_scale_px = 1.0;          // residual (pixels) where the robust loss bends, > 0
  int reference_camera = 0;            // camera whose pose is fixed (the world frame), >= 0
  int max_iterations = 200;            // Levenberg-Marquardt iterations, >= 1
  double function_tolerance = 1e-12;   // relative cost change to stop at, in (0, 1)
  double parameter_tolerance = 1e-12;  // relative step size to stop at, in (0, 1)
  int num_threads = 1;                 // Ceres threads, >= 1

  void Validate() const;  // OptionsError naming field, value, rule
};

// The corners of one board pose as one camera saw them.
struct BoardObservation {
  int camera = 0;                           // index into the cameras
  int board_pose = 0;                       // index into the board poses
  std::vector<Eigen::Vector2d> corners_px;  // board corner order, one per corner
};

struct BundleAdjustmentSummary {
  double initial_rms_px = 0;          // RMS corner reprojection distance before
  double final_rms_px = 0;            // and after
  std::vector<double> camera_rms_px;  // after, per camera (0 for a camera with no corners)
  std::vector<int> camera_corners;    // observed corners per camera
  int iterations = 0;
  bool converged = false;   // Ceres reported convergence (not a limit or failure)
  std::string termination;  // Ceres' termination type and message
};

// Refines `cameras` and `world_from_board` in place. Observations name
// cameras and board poses by index (checked with assert). No I/O.
BundleAdjustmentSummary AdjustBundle(const BundleAdjustmentOptions& options,
                                     const std::vector<Eigen::Vector3d>& corners_in_board,
                                     const std::vector<BoardObservation>& observations,
                                     std::vector<Camera>* cameras,
                                     std::vector<Eigen::Isometry3d>* world_from_board);

// RMS of the corner reprojection distances of `observations`, all cameras
// (first) and per camera (second). No I/O.
std::pair<double, std::vector<double>> ReprojectionRms(
    const std::vector<Eigen::Vector3d>& corners_in_board,
    const std::vector<BoardObservation>& observations, const std::vector<Camera>& cameras,
    const std::vector<Eigen::Isometry3d>& world_from_board);

}  // namespace hair4d::calib
