// The error of calibration inputs from which no rig can be computed: a camera
// that never sees the board, too few views for its intrinsics, too few frames
// shared with the other cameras to link it. Subject: the camera's stream (or
// its name); reason: what was found and what is needed.
#pragma once

#include "core/util/error.h"

namespace hair4d::calib {

class CalibrationError : public Error {
 public:
  using Error::Error;
};

}  // namespace hair4d::calib
