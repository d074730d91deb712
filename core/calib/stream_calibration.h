// `hair4d calibrate` as library calls: the rig from a folder of checkerboard streams
// (calibration_io.h), then rig.json and the calibration report beside it.
//   CalibrateFromStreams: finds each camera's stream, looks for the board in the same evenly
//     spaced frames of every camera, and calibrates the rig (calibration.h);
//   WriteStreamCalibration: writes rig.json (core/io/rig_json.h) and calibration.json
//     (calibration_io.h), after the caller has shown the result.
// Units as in calibration.h: metres, pixels; the first camera is the world frame.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "core/calib/calibration.h"
#include "core/calib/calibration_io.h"

namespace hair4d::calib {

struct StreamCalibrationRequest {
  std::filesystem::path streams;  // one %06d.png frame folder or .mp4/.avi video per camera
  // Camera names in rig order, the first the world frame; empty = every stream, sorted.
  std::vector<std::string> cameras;
  std::filesystem::path rig_path = "rig.json";  // rig.json to write
  std::filesystem::path report_path;  // the report; empty = calibration.json beside rig_path
  int max_frames = 0;                 // frames per camera looked at, evenly spaced, >= 0; 0 = all
  CalibrationOptions options;         // board, distortion, bundle adjustment (calibration.h)
  CornerDetectionOptions detection;   // finding the board's corners (corner_detection.h)
};

// How the calibration talks to its caller; every member may be empty.
struct StreamCalibrationCallbacks {
  // Frames looked at so far of `total` (>= 1; a video's stated frame count may be wrong, so
  // done may stop short of it), and the camera being read: once with done = 0 before the
  // first frame, then after each frame.
  std::function<void(int done, int total, const std::string& camera)> progress;
  // After the board has been looked for in every stream, before the rig is calibrated.
  std::function<void(const std::vector<CameraDetections>&)> detected;
  std::function<void(const std::string&)> warn;  // the bundle adjustment did not converge
};

struct StreamCalibration {
  std::vector<CameraStream> streams;  // rig order
  CalibrationOptions options;         // the request's, for the report
  CalibrationResult result;
  std::filesystem::path rig_path;     // where WriteStreamCalibration writes the rig
  std::filesystem::path report_path;  // and the report
};

// Throws OptionsError naming --max-frames or the CalibrationOptions field, the errors of
// FindCameraStreams and DetectBoardInStream naming the folder or file, and CalibrationError
// naming a camera's stream when it saw the board too rarely or cannot be linked.
StreamCalibration CalibrateFromStreams(const StreamCalibrationRequest& request,
                                       const StreamCalibrationCallbacks& callbacks);

// Writes calibration.result.rig to rig_path and the report to report_path, each atomically.
// Throws the errors of WriteRigJson and WriteCalibrationReport, naming the file.
void WriteStreamCalibration(const StreamCalibration& calibration);

}  // namespace hair4d::calib
