#include "pipeline/frame_range.h"

#include <cctype>

#include "core/util/error.h"

namespace hair4d {
namespace {

int ParseIndex(const std::string& text, const std::string& whole) {
  if (text.empty() || text.size() > 9) {
    throw OptionsError("--frames", "'" + whole + "' is not a frame range A:B");
  }
  for (char c : text) {
    if (!std::isdigit(static_cast<unsigned char>(c))) {
      throw OptionsError("--frames",
                         "'" + whole + "': '" + text + "' is not a non-negative frame index");
    }
  }
  return std::stoi(text);
}

}  // namespace

FrameRange ParseFrameRange(const std::string& text, int frame_count) {
  FrameRange range{0, frame_count};
  const size_t colon = text.find(':');
  if (colon == std::string::npos) {
    if (!text.empty()) {
      range.first = ParseIndex(text, text);
      range.last = range.first + 1;
    }
  } else {
    const std::string a = text.substr(0, colon), b = text.substr(colon + 1);
    if (!a.empty()) range.first = ParseIndex(a, text);
    if (!b.empty()) range.last = ParseIndex(b, text);
  }
  if (range.last <= range.first) {
    throw OptionsError("--frames", "'" + text + "' is empty: the end must be after the start");
  }
  if (range.last > frame_count) {
    throw OptionsError("--frames", "'" + text + "' reaches frame " +
                                       std::to_string(range.last - 1) + ", but the capture has " +
                                       std::to_string(frame_count) + " frames (0.." +
                                       std::to_string(frame_count - 1) + ")");
  }
  return range;
}

}  // namespace hair4d
