// Reading calibration streams and writing the calibration report.
//
// Streams: a folder holding, per camera, either a sub-folder <camera>/ of
// %06d.png frames (frame index = the number in the name) or one video
// <camera>.mp4 / <camera>.avi (frame index = position in the video). There is
// no rig.json yet: it is what calibration writes.
//
// Report (calibration.json, written next to rig.json):
//   { "format_version": 1, "rig": "<rig.json path>",
//     "board": { "inner_cols", "inner_rows", "square_m" },
//     "options": { "distortion", "robust_loss", "robust_loss_px", ... },
//     "cameras": [ { "name", "source", "frames_read", "frames_with_board",
//                    "intrinsics_rms_px", "final_rms_px",
//                    "K": [fx, fy, cx, cy], "distortion": [5], "center_m": [3] } ],
//     "baselines": [ { "a", "b", "length_m" } ],
//     "links": [ { "parent", "child", "shared_frames", "inlier_frames",
//                  "rotation_spread_deg" } ],
//     "bundle_adjustment": { "initial_rms_px", "final_rms_px", "iterations",
//                            "converged", "termination", "board_poses" } }
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "core/calib/calibration.h"

namespace hair4d::calib {

struct CameraStream {
  std::string camera;
  std::filesystem::path path;  // the frame folder or the video file
  bool is_video = false;
  int frame_count = 0;  // frames in the folder, or the video's stated frame count (may be 0)
};

// The stream of each camera in `cameras`, or, when `cameras` is empty, of every
// sub-folder holding %06d.png frames and every .mp4/.avi video in `dir`
// (sorted by name). Throws IoError naming the folder or the missing camera's
// expected paths; a camera with both a folder and a video is a MismatchError.
std::vector<CameraStream> FindCameraStreams(const std::filesystem::path& dir,
                                            const std::vector<std::string>& cameras);

// Detects the board in frames 0, step, 2 step, ... of `stream` (at most
// `max_frames` of them when > 0). `on_frame(done)` is called after each frame.
// Throws IoError / FormatError naming the file, MismatchError if the image size
// changes within the stream.
CameraDetections DetectBoardInStream(const CameraStream& stream, const CalibrationBoard& board,
                                     const CornerDetectionOptions& options, int step,
                                     int max_frames, const std::function<void(int done)>& on_frame);

// The report JSON text (format above).
std::string CalibrationReportJson(const CalibrationResult& result,
                                  const CalibrationOptions& options,
                                  const std::vector<CameraStream>& streams,
                                  const std::filesystem::path& rig_path);

// Writes the report atomically. Throws IoError naming `path`.
void WriteCalibrationReport(const std::filesystem::path& path, const CalibrationResult& result,
                            const CalibrationOptions& options,
                            const std::vector<CameraStream>& streams,
                            const std::filesystem::path& rig_path);

}  // namespace hair4d::calib
