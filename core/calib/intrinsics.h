// Per-camera intrinsics from board views (Zhang's method through
// cv::calibrateCamera), and board poses in a camera (cv::solvePnP).
//
// Z. Zhang, "A flexible new technique for camera calibration", PAMI 2000.
// Pixels as in core/geometry/camera.h (OpenCV: (0, 0) is the centre of the
// top-left pixel); distortion is OpenCV's (k1, k2, p1, p2, k3).
#pragma once

#include <Eigen/Geometry>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/calib/calibration_board.h"
#include "core/calib/corner_detection.h"
#include "core/geometry/camera.h"

namespace hair4d::calib {

// Which distortion coefficients are estimated; the others stay zero.
enum class DistortionModel {
  kNone,    // pinhole, all five zero
  kRadial,  // k1, k2
  kFull,    // k1, k2, p1, p2, k3
};

std::string DistortionModelName(DistortionModel model);  // "none", "radial", "full"
std::optional<DistortionModel> ParseDistortionModel(const std::string& name);

struct IntrinsicsResult {
  Camera camera;       // name, size, K and distortion; R = I, t = 0
  double rms_px = 0;   // cv::calibrateCamera's RMS reprojection error
  int views_used = 0;  // board views given to cv::calibrateCamera
};

// Intrinsics of the camera of `detections` from at most `max_views` of its
// board views, spread evenly over the frames. Throws CalibrationError
// (calibration_error.h) naming the camera's source when it has fewer than
// `min_views` views. No I/O.
IntrinsicsResult CalibrateIntrinsics(const CameraDetections& detections,
                                     const CalibrationBoard& board, DistortionModel model,
                                     int min_views, int max_views);

// cam_from_board of every frame of `detections` (planar PnP, IPPE, then
// Levenberg-Marquardt), with the intrinsics of `camera`. No I/O.
std::map<int, Eigen::Isometry3d> EstimateBoardPoses(const CameraDetections& detections,
                                                    const CalibrationBoard& board,
                                                    const Camera& camera);

}  // namespace hair4d::calib
