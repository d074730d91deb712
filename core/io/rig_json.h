// rig.json: the cameras of a capture and its frame rate.
//
//   { "frame_rate_hz": 100,
//     "cameras": [ { "name": "cam0", "width": 640, "height": 480,
//                    "K": [fx, fy, cx, cy],                 pixels
//                    "distortion": [k1, k2, p1, p2, k3],    OpenCV model
//                    "R": [r00, r01, ..., r22],             cam_from_world, row-major
//                    "t": [tx, ty, tz],                     cam_from_world, metres
//                    "time_offset_s": 0.0 } ] }
//
// Every field is required except "distortion" (default zeros) and
// "time_offset_s" (default 0). Unknown keys are errors. Validation checks:
// finite numbers, positive focal lengths and image sizes, R orthonormal to 1e-6
// with det +1, unique non-empty camera names, frame rate > 0, at least one camera.
// Messages name the file, the camera and the field.
#pragma once

#include <filesystem>
#include <string>

#include "core/geometry/rig.h"

namespace hair4d {

// Parses and validates rig JSON text. `source` names the file in messages.
// Throws FormatError.
Rig ParseRigJson(const std::string& text, const std::string& source);

// Reads and validates rig.json. Throws IoError (unreadable) or FormatError.
Rig ReadRigJson(const std::filesystem::path& path);

// Checks a rig in memory with the same rules as the reader; `source` names it.
void ValidateRig(const Rig& rig, const std::string& source);

// Serialises a rig (full double precision, round-trips exactly).
std::string RigToJson(const Rig& rig);

// Validates (FormatError naming `path`, as ValidateRig), then writes atomically
// (IoError).
void WriteRigJson(const Rig& rig, const std::filesystem::path& path);

}  // namespace hair4d
