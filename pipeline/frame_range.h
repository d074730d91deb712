// --frames A:B: the half-open frame range [A, B) of a command. "A:" runs to the
// end, ":B" starts at 0, "A" alone is the single frame A, "" or ":" is all.
#pragma once

#include <string>

namespace hair4d {

struct FrameRange {
  int first = 0;  // inclusive
  int last = 0;   // exclusive
  int size() const { return last - first; }
};

// Parses `text` against a capture of `frame_count` frames. Throws OptionsError
// naming "--frames" and the reason (not a number, empty range, out of range).
FrameRange ParseFrameRange(const std::string& text, int frame_count);

}  // namespace hair4d
