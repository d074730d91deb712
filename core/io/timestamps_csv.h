// The timestamps.csv of an image folder (docs/FORMATS.md, "Timestamps"): one
// camera's frame times, in seconds on that camera's clock (synchronisation adds
// the camera's rig.json time_offset_s, stream_sync.h).
//
//   frame,time_s
//   0,0.000000
//   1,0.010000
//   2,0.020100
//
// The header line "frame,time_s" first, then one line "<frame>,<time_s>" per
// frame: frames 0, 1, 2, ... in order (integers), times finite decimal numbers
// with |time_s| <= 1e9, never decreasing (an equal time is a duplicated frame).
// Blank lines are ignored; CRLF line ends and spaces or tabs around fields are
// accepted. That there is one line per frame file is the caller's check.
//
// Errors: FormatError "<source>:<line>: <reason>" for a bad line, "<source>:
// <reason>" for a file without header or frames; reading: IoError naming the file.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace hair4d {

// Parses the text of a timestamps.csv; `source` names it in messages. Returns
// time_s per frame, at least one.
std::vector<double> ParseTimestampsCsv(const std::string& text, const std::string& source);

// Reads and parses the timestamps.csv `file` (messages name its path).
std::vector<double> ReadTimestampsCsv(const std::filesystem::path& file);

}  // namespace hair4d
