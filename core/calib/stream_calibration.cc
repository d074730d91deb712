#include "core/calib/stream_calibration.h"

#include <algorithm>

#include "core/io/rig_json.h"
#include "core/util/error.h"

namespace hair4d::calib {
namespace fs = std::filesystem;

namespace {

// Every `step`-th frame, so that no camera looks at more than `max_frames` (> 0) frames;
// all cameras step alike, so they look at the same frames.
int FrameStep(const std::vector<CameraStream>& streams, int max_frames) {
  int min_count = 0;
  for (const CameraStream& s : streams) {
    if (s.frame_count > 0) {
      min_count = min_count == 0 ? s.frame_count : std::min(min_count, s.frame_count);
    }
  }
  if (max_frames > 0 && min_count > max_frames) return (min_count + max_frames - 1) / max_frames;
  return 1;
}

// Frames looked at over all streams, as far as their stated frame counts tell.
int FramesToRead(const std::vector<CameraStream>& streams, int step, int max_frames) {
  int total = 0;
  for (const CameraStream& s : streams) {
    const int frames = s.frame_count > 0 ? (s.frame_count + step - 1) / step : 0;
    total += max_frames > 0 ? std::min(frames, max_frames) : frames;
  }
  return total;
}

}  // namespace

StreamCalibration CalibrateFromStreams(const StreamCalibrationRequest& request,
                                       const StreamCalibrationCallbacks& callbacks) {
  if (request.max_frames < 0) {
    throw OptionsError("--max-frames",
                       std::to_string(request.max_frames) + "; must be >= 0 (0 = all)");
  }
  request.options.Validate();
  StreamCalibration calibration;
  calibration.options = request.options;
  calibration.rig_path = request.rig_path;
  calibration.report_path = request.report_path.empty()
                                ? request.rig_path.parent_path() / "calibration.json"
                                : request.report_path;
  calibration.streams = FindCameraStreams(request.streams, request.cameras);
  const std::vector<CameraStream>& streams = calibration.streams;

  const int step = FrameStep(streams, request.max_frames);
  const int total = FramesToRead(streams, step, request.max_frames);
  const int shown_total = std::max(total, 1);
  if (callbacks.progress) {
    callbacks.progress(0, shown_total, streams.empty() ? "" : streams.front().camera);
  }
  std::vector<CameraDetections> detections;
  int done_before = 0;
  for (const CameraStream& s : streams) {
    detections.push_back(DetectBoardInStream(
        s, request.options.board, request.detection, step, request.max_frames, [&](int done) {
          if (callbacks.progress) {
            callbacks.progress(std::min(done_before + done, total), shown_total, s.camera);
          }
        }));
    done_before += detections.back().frames_read;
  }
  if (callbacks.detected) callbacks.detected(detections);

  calibration.result = CalibrateRig(detections, request.options);
  const BundleAdjustmentSummary& ba = calibration.result.bundle_adjustment;
  if (!ba.converged && callbacks.warn) {
    callbacks.warn("bundle adjustment did not converge: " + ba.termination);
  }
  return calibration;
}

void WriteStreamCalibration(const StreamCalibration& calibration) {
  WriteRigJson(calibration.result.rig, calibration.rig_path);
  WriteCalibrationReport(calibration.report_path, calibration.result, calibration.options,
                         calibration.streams, calibration.rig_path);
}

}  // namespace hair4d::calib
