// A synchronised multi-camera rig: the cameras and the frame rate. Time of frame
// k for camera c is k / frame_rate_hz + cameras[c].time_offset_s.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/geometry/camera.h"

namespace hair4d {

struct Rig {
  double frame_rate_hz = 100.0;
  std::vector<Camera> cameras;

  // Index of the camera named `name`, or std::nullopt.
  std::optional<int> FindCamera(const std::string& name) const;
  // Time of frame `frame` for camera `camera_index`, in seconds.
  double FrameTime(int camera_index, int frame) const {
    return frame / frame_rate_hz + cameras[camera_index].time_offset_s;
  }
};

}  // namespace hair4d
