#include "core/calib/calibration.h"

#include <cmath>
#include <map>

#include "core/util/error.h"

namespace hair4d::calib {

void CalibrationOptions::Validate() const {
  board.Validate();
  if (min_views_per_camera < 3) {
    throw OptionsError("calibration.min_views_per_camera",
                       std::to_string(min_views_per_camera) + "; must be at least 3");
  }
  if (max_intrinsics_views < min_views_per_camera) {
    throw OptionsError("calibration.max_intrinsics_views",
                       std::to_string(max_intrinsics_views) +
                           "; must be at least min_views_per_camera (" +
                           std::to_string(min_views_per_camera) + ")");
  }
  if (min_shared_frames < 1) {
    throw OptionsError("calibration.min_shared_frames",
                       std::to_string(min_shared_frames) + "; must be at least 1");
  }
  if (reference_camera < 0) {
    throw OptionsError("calibration.reference_camera",
                       std::to_string(reference_camera) + "; must be a camera index >= 0");
  }
  if (!(frame_rate_hz > 0.0) || !std::isfinite(frame_rate_hz)) {
    throw OptionsError("calibration.frame_rate_hz",
                       std::to_string(frame_rate_hz) + " Hz; must be a finite value > 0");
  }
  bundle_adjustment.Validate();
}

std::vector<Baseline> Baselines(const Rig& rig) {
  std::vector<Baseline> baselines;
  const int n = static_cast<int>(rig.cameras.size());
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      baselines.push_back({a, b, (rig.cameras[a].Center() - rig.cameras[b].Center()).norm()});
    }
  }
  return baselines;
}

CalibrationResult CalibrateRig(const std::vector<CameraDetections>& detections,
                               const CalibrationOptions& options) {
  options.Validate();
  const int n = static_cast<int>(detections.size());
  if (n == 0) throw CalibrationError("calibration", "no cameras to calibrate");
  if (options.reference_camera >= n) {
    throw OptionsError(
        "calibration.reference_camera",
        std::to_string(options.reference_camera) + "; there are " + std::to_string(n) + " cameras");
  }

  CalibrationResult result;
  result.rig.frame_rate_hz = options.frame_rate_hz;
  std::vector<std::map<int, Eigen::Isometry3d>> cam_from_board(n);
  std::vector<std::string> sources(n);
  for (int c = 0; c < n; ++c) {
    const CameraDetections& d = detections[c];
    sources[c] = d.source.empty() ? d.name : d.source;
    for (const auto& [frame, corners] : d.corners_px) {
      if (static_cast<int>(corners.size()) != options.board.CornerCount()) {
        throw MismatchError(sources[c], "frame " + std::to_string(frame) + " has " +
                                            std::to_string(corners.size()) +
                                            " corners, the board " +
                                            std::to_string(options.board.CornerCount()));
      }
    }
    const IntrinsicsResult intrinsics =
        CalibrateIntrinsics(d, options.board, options.distortion, options.min_views_per_camera,
                            options.max_intrinsics_views);
    result.rig.cameras.push_back(intrinsics.camera);
    cam_from_board[c] = EstimateBoardPoses(d, options.board, intrinsics.camera);
    CameraCalibrationSummary summary;
    summary.name = d.name;
    summary.frames_read = d.frames_read;
    summary.frames_with_board = static_cast<int>(d.corners_px.size());
    summary.intrinsics_rms_px = intrinsics.rms_px;
    result.cameras.push_back(summary);
  }

  ExtrinsicsOptions extrinsics_options;
  extrinsics_options.reference_camera = options.reference_camera;
  extrinsics_options.min_shared_frames = options.min_shared_frames;
  const RigInitialization init = InitializeRig(cam_from_board, sources, extrinsics_options);
  result.links = init.links;
  for (int c = 0; c < n; ++c) {
    result.rig.cameras[c].R = init.cam_from_world[c].linear();
    result.rig.cameras[c].t = init.cam_from_world[c].translation();
  }

  // Board poses by index, and the observations that use them.
  std::map<int, int> pose_index;
  std::vector<Eigen::Isometry3d> world_from_board;
  for (const auto& [frame, pose] : init.world_from_board) {
    pose_index[frame] = static_cast<int>(world_from_board.size());
    world_from_board.push_back(pose);
  }
  std::vector<BoardObservation> observations;
  for (int c = 0; c < n; ++c) {
    for (const auto& [frame, corners] : detections[c].corners_px) {
      if (!cam_from_board[c].count(frame)) continue;  // PnP failed
      observations.push_back({c, pose_index.at(frame), corners});
    }
  }
  result.board_poses = static_cast<int>(world_from_board.size());

  BundleAdjustmentOptions ba = options.bundle_adjustment;
  ba.distortion = options.distortion;
  ba.reference_camera = options.reference_camera;
  result.bundle_adjustment = AdjustBundle(ba, options.board.CornersInBoard(), observations,
                                          &result.rig.cameras, &world_from_board);
  for (int c = 0; c < n; ++c) {
    result.cameras[c].final_rms_px = result.bundle_adjustment.camera_rms_px[c];
  }
  result.baselines = Baselines(result.rig);
  return result;
}

}  // namespace hair4d::calib
