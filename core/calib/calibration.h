// Multi-camera rig calibration from checkerboard detections: per-camera
// intrinsics (Zhang, cv::calibrateCamera), board poses per camera (PnP), an
// initial rig through a spanning tree of shared views (extrinsics.h), then
// bundle adjustment of everything (bundle_adjustment.h).
//
// The reference camera (the first, by default) is the world frame: its R = I,
// t = 0. Metres, pixels and distortion as in core/geometry/camera.h. No I/O:
// calibration_io.h reads streams and writes the report.
#pragma once

#include <string>
#include <vector>

#include "core/calib/bundle_adjustment.h"
#include "core/calib/calibration_board.h"
#include "core/calib/calibration_error.h"
#include "core/calib/corner_detection.h"
#include "core/calib/extrinsics.h"
#include "core/calib/intrinsics.h"
#include "core/geometry/rig.h"

namespace hair4d::calib {

struct CalibrationOptions {
  CalibrationBoard board;
  // Distortion coefficients estimated, by cv::calibrateCamera and by the
  // bundle adjustment (this overrides bundle_adjustment.distortion); docs/DEFAULTS.md.
  DistortionModel distortion = DistortionModel::kRadial;
  int min_views_per_camera = 4;   // frames a camera must see the whole board in, >= 3
  int max_intrinsics_views = 40;  // views given to cv::calibrateCamera, >= min_views_per_camera
  int min_shared_frames = 2;      // frames two cameras must share to be linked, >= 1
  int reference_camera = 0;       // index of the world camera, >= 0
  double frame_rate_hz = 100.0;   // written to the rig, > 0
  BundleAdjustmentOptions bundle_adjustment;

  void Validate() const;  // OptionsError naming field, value, rule
};

struct CameraCalibrationSummary {
  std::string name;
  int frames_read = 0;
  int frames_with_board = 0;
  double intrinsics_rms_px = 0;  // cv::calibrateCamera, this camera alone
  double final_rms_px = 0;       // after bundle adjustment, rig-wide poses
};

struct Baseline {
  int camera_a = 0;
  int camera_b = 0;
  double length_m = 0;  // distance between the camera centres
};

struct CalibrationResult {
  Rig rig;
  std::vector<CameraCalibrationSummary> cameras;
  std::vector<Baseline> baselines;  // every pair, a < b
  std::vector<CameraLink> links;    // spanning tree used for the initial rig
  int board_poses = 0;              // frames seen by at least one camera
  BundleAdjustmentSummary bundle_adjustment;
};

// Distances between every pair of camera centres (a < b).
std::vector<Baseline> Baselines(const Rig& rig);

// The rig from per-camera detections (one per camera, same frame numbering).
// Throws OptionsError for bad options, CalibrationError naming the camera's
// source when a camera has too few board views or cannot be linked.
CalibrationResult CalibrateRig(const std::vector<CameraDetections>& detections,
                               const CalibrationOptions& options);

}  // namespace hair4d::calib
