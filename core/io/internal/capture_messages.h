// Wording shared by the units of the capture reader (stream_discovery.cc,
// stream_sync.cc, capture_reader.cc), so that their messages name cameras and
// count things alike. Not a public API.
#pragma once

#include <string>

namespace hair4d::internal {

// "camera '<name>'".
inline std::string CameraText(const std::string& camera) { return "camera '" + camera + "'"; }

// "1 frame", "3 frames".
inline std::string Plural(long long n, const std::string& one, const std::string& many) {
  return std::to_string(n) + " " + (n == 1 ? one : many);
}

}  // namespace hair4d::internal
