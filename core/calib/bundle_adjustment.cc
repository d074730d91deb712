#include "core/calib/bundle_adjustment.h"

#include <ceres/ceres.h>

#include <array>
#include <cassert>
#include <cmath>

#include "core/calib/internal/reprojection_error.h"
#include "core/util/error.h"

namespace hair4d::calib {
namespace {

using Pose6 = std::array<double, 6>;  // angle-axis, translation

Pose6 ToPose6(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation) {
  const Eigen::AngleAxisd aa(rotation);
  const Eigen::Vector3d v = aa.angle() * aa.axis();
  return {v.x(), v.y(), v.z(), translation.x(), translation.y(), translation.z()};
}

Eigen::Matrix3d RotationOf(const Pose6& p) {
  const Eigen::Vector3d v(p[0], p[1], p[2]);
  const double angle = v.norm();
  if (angle < 1e-15) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, v / angle).toRotationMatrix();
}

Eigen::Vector3d TranslationOf(const Pose6& p) { return {p[3], p[4], p[5]}; }

ceres::LossFunction* MakeLoss(RobustLoss loss, double scale_px) {
  switch (loss) {
    case RobustLoss::kNone:
      return nullptr;
    case RobustLoss::kHuber:
      return new ceres::HuberLoss(scale_px);
    case RobustLoss::kCauchy:
      return new ceres::CauchyLoss(scale_px);
  }
  return nullptr;
}

void CheckFraction(const char* field, double value) {
  if (!(value > 0.0 && value < 1.0)) {
    throw OptionsError(std::string("bundle_adjustment.") + field,
                       std::to_string(value) + "; must be in (0, 1)");
  }
}

}  // namespace

std::string RobustLossName(RobustLoss loss) {
  switch (loss) {
    case RobustLoss::kNone:
      return "none";
    case RobustLoss::kHuber:
      return "huber";
    case RobustLoss::kCauchy:
      return "cauchy";
  }
  return "none";
}

void BundleAdjustmentOptions::Validate() const {
  if (!(loss_scale_px > 0.0) || !std::isfinite(loss_scale_px)) {
    throw OptionsError("bundle_adjustment.loss_scale_px",
                       std::to_string(loss_scale_px) + " px; must be a finite value > 0");
  }
  if (reference_camera < 0) {
    throw OptionsError("bundle_adjustment.reference_camera",
                       std::to_string(reference_camera) + "; must be a camera index >= 0");
  }
  if (max_iterations < 1) {
    throw OptionsError("bundle_adjustment.max_iterations",
                       std::to_string(max_iterations) + "; must be at least 1");
  }
  CheckFraction("function_tolerance", function_tolerance);
  CheckFraction("parameter_tolerance", parameter_tolerance);
  if (num_threads < 1) {
    throw OptionsError("bundle_adjustment.num_threads",
                       std::to_string(num_threads) + "; must be at least 1");
  }
}

std::pair<double, std::vector<double>> ReprojectionRms(
    const std::vector<Eigen::Vector3d>& corners_in_board,
    const std::vector<BoardObservation>& observations, const std::vector<Camera>& cameras,
    const std::vector<Eigen::Isometry3d>& world_from_board) {
  std::vector<double> sum(cameras.size(), 0.0);
  std::vector<int> count(cameras.size(), 0);
  double total = 0;
  int total_count = 0;
  for (const BoardObservation& obs : observations) {
    const Camera& camera = cameras[obs.camera];
    const Eigen::Isometry3d& board = world_from_board[obs.board_pose];
    for (size_t i = 0; i < obs.corners_px.size(); ++i) {
      const Eigen::Vector3d in_cam = camera.CamFromWorld(board * corners_in_board[i]);
      const double e2 = (camera.ProjectCam(in_cam) - obs.corners_px[i]).squaredNorm();
      sum[obs.camera] += e2;
      ++count[obs.camera];
      total += e2;
      ++total_count;
    }
  }
  std::vector<double> per_camera(cameras.size(), 0.0);
  for (size_t c = 0; c < cameras.size(); ++c) {
    if (count[c] > 0) per_camera[c] = std::sqrt(sum[c] / count[c]);
  }
  return {total_count > 0 ? std::sqrt(total / total_count) : 0.0, per_camera};
}

BundleAdjustmentSummary AdjustBundle(const BundleAdjustmentOptions& options,
                                     const std::vector<Eigen::Vector3d>& corners_in_board,
                                     const std::vector<BoardObservation>& observations,
                                     std::vector<Camera>* cameras,
                                     std::vector<Eigen::Isometry3d>* world_from_board) {
  options.Validate();
  assert(cameras && world_from_board);
  const int n_cameras = static_cast<int>(cameras->size());
  if (options.reference_camera >= n_cameras) {
    throw OptionsError("bundle_adjustment.reference_camera",
                       std::to_string(options.reference_camera) + "; there are " +
                           std::to_string(n_cameras) + " cameras");
  }

  BundleAdjustmentSummary summary;
  summary.initial_rms_px =
      ReprojectionRms(corners_in_board, observations, *cameras, *world_from_board).first;

  // Parameter blocks.
  std::vector<std::array<double, 4>> intrinsics(n_cameras);
  std::vector<std::array<double, 5>> distortion(n_cameras);
  std::vector<Pose6> cam_pose(n_cameras);
  for (int c = 0; c < n_cameras; ++c) {
    const Camera& cam = (*cameras)[c];
    intrinsics[c] = {cam.fx, cam.fy, cam.cx, cam.cy};
    for (int i = 0; i < 5; ++i) distortion[c][i] = cam.distortion[i];
    cam_pose[c] = ToPose6(cam.R, cam.t);
  }
  std::vector<Pose6> board_pose(world_from_board->size());
  for (size_t b = 0; b < board_pose.size(); ++b) {
    board_pose[b] = ToPose6((*world_from_board)[b].linear(), (*world_from_board)[b].translation());
  }

  ceres::Problem problem;
  summary.camera_corners.assign(n_cameras, 0);
  std::vector<bool> camera_used(n_cameras, false);
  for (const BoardObservation& obs : observations) {
    assert(obs.camera >= 0 && obs.camera < n_cameras);
    assert(obs.board_pose >= 0 && obs.board_pose < static_cast<int>(board_pose.size()));
    assert(obs.corners_px.size() == corners_in_board.size());
    camera_used[obs.camera] = true;
    for (size_t i = 0; i < obs.corners_px.size(); ++i) {
      problem.AddResidualBlock(
          internal::BoardCornerReprojectionError::Create(obs.corners_px[i], corners_in_board[i]),
          MakeLoss(options.loss, options.loss_scale_px), intrinsics[obs.camera].data(),
          distortion[obs.camera].data(), cam_pose[obs.camera].data(),
          board_pose[obs.board_pose].data());
      ++summary.camera_corners[obs.camera];
    }
  }

  for (int c = 0; c < n_cameras; ++c) {
    if (!camera_used[c]) continue;
    if (c == options.reference_camera) problem.SetParameterBlockConstant(cam_pose[c].data());
    if (!options.refine_intrinsics) {
      problem.SetParameterBlockConstant(intrinsics[c].data());
      problem.SetParameterBlockConstant(distortion[c].data());
      continue;
    }
    switch (options.distortion) {
      case DistortionModel::kNone:
        problem.SetParameterBlockConstant(distortion[c].data());
        break;
      case DistortionModel::kRadial:
        problem.SetManifold(distortion[c].data(), new ceres::SubsetManifold(5, {2, 3, 4}));
        break;
      case DistortionModel::kFull:
        break;
    }
  }

  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_SCHUR;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.function_tolerance = options.function_tolerance;
  solver_options.parameter_tolerance = options.parameter_tolerance;
  solver_options.gradient_tolerance = 1e-14;
  solver_options.num_threads = options.num_threads;
  solver_options.logging_type = ceres::SILENT;
  ceres::Solver::Summary ceres_summary;
  if (problem.NumResidualBlocks() > 0) ceres::Solve(solver_options, &problem, &ceres_summary);

  for (int c = 0; c < n_cameras; ++c) {
    Camera& cam = (*cameras)[c];
    cam.fx = intrinsics[c][0];
    cam.fy = intrinsics[c][1];
    cam.cx = intrinsics[c][2];
    cam.cy = intrinsics[c][3];
    for (int i = 0; i < 5; ++i) cam.distortion[i] = distortion[c][i];
    if (c == options.reference_camera) continue;  // held fixed: keep R, t exactly
    cam.R = RotationOf(cam_pose[c]);
    cam.t = TranslationOf(cam_pose[c]);
  }
  for (size_t b = 0; b < board_pose.size(); ++b) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = RotationOf(board_pose[b]);
    pose.translation() = TranslationOf(board_pose[b]);
    (*world_from_board)[b] = pose;
  }

  const auto [final_rms, per_camera] =
      ReprojectionRms(corners_in_board, observations, *cameras, *world_from_board);
  summary.final_rms_px = final_rms;
  summary.camera_rms_px = per_camera;
  summary.iterations = static_cast<int>(ceres_summary.iterations.size());
  summary.converged = ceres_summary.termination_type == ceres::CONVERGENCE;
  summary.termination =
      std::string(ceres::TerminationTypeToString(ceres_summary.termination_type)) + ": " +
      ceres_summary.message;
  return summary;
}

}  // namespace hair4d::calib
