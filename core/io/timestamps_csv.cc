#include "core/io/timestamps_csv.h"

#include <charconv>
#include <cmath>
#include <string_view>

#include "core/util/error.h"
#include "core/util/file_util.h"

namespace hair4d {

namespace {

// Largest |time_s| in a timestamps file.
constexpr double kMaxAbsTime_s = 1e9;

std::string_view TrimView(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// At most 40 characters of `s`, with non-printable bytes shown as '?'.
std::string Excerpt(std::string_view s) {
  std::string out;
  for (const char ch : s.substr(0, 40)) {
    const unsigned char u = static_cast<unsigned char>(ch);
    out += (u >= 32 && u < 127) ? ch : '?';
  }
  if (s.size() > 40) out += "...";
  return out;
}

}  // namespace

std::vector<double> ParseTimestampsCsv(const std::string& text, const std::string& source) {
  std::vector<double> times;
  std::string previous_text;
  bool header = false;
  size_t pos = 0;
  int line_number = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    std::string_view line(text.data() + pos, end - pos);
    pos = end + 1;
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    line = TrimView(line);
    if (line.empty()) continue;
    const std::string where = source + ":" + std::to_string(line_number);
    const size_t comma = line.find(',');
    const bool two_fields =
        comma != std::string_view::npos && line.find(',', comma + 1) == std::string_view::npos;
    const std::string_view first = two_fields ? TrimView(line.substr(0, comma)) : line;
    const std::string_view second = two_fields ? TrimView(line.substr(comma + 1)) : "";
    if (!header) {
      if (!two_fields || first != "frame" || second != "time_s") {
        throw FormatError(where, "expected the header 'frame,time_s', got '" + Excerpt(line) + "'");
      }
      header = true;
      continue;
    }
    if (!two_fields) {
      throw FormatError(where,
                        "expected '<frame>,<time_s>' (two fields), got '" + Excerpt(line) + "'");
    }
    long long frame = -1;
    const auto frame_end = first.data() + first.size();
    const auto parsed_frame = std::from_chars(first.data(), frame_end, frame);
    if (first.empty() || parsed_frame.ec != std::errc() || parsed_frame.ptr != frame_end) {
      throw FormatError(where, "frame '" + Excerpt(first) + "' is not an integer");
    }
    if (frame != static_cast<long long>(times.size())) {
      throw FormatError(where, "frame " + std::to_string(frame) + " where frame " +
                                   std::to_string(times.size()) +
                                   " was expected (one line per frame file, in order from 0)");
    }
    double time_s = 0.0;
    const auto time_end = second.data() + second.size();
    const auto parsed_time = std::from_chars(second.data(), time_end, time_s);
    if (second.empty() || parsed_time.ec != std::errc() || parsed_time.ptr != time_end) {
      throw FormatError(where, "time_s '" + Excerpt(second) + "' is not a number");
    }
    if (!std::isfinite(time_s) || std::abs(time_s) > kMaxAbsTime_s) {
      throw FormatError(
          where, "time_s '" + Excerpt(second) + "' is not a finite number of seconds within +-1e9");
    }
    if (!times.empty() && time_s < times.back()) {
      throw FormatError(where, "time_s " + Excerpt(second) + " is before the previous frame's " +
                                   previous_text + " (times must not decrease)");
    }
    times.push_back(time_s);
    previous_text = Excerpt(second);
  }
  if (!header) {
    throw FormatError(source,
                      "file is empty (expected the header 'frame,time_s', then one "
                      "line '<frame>,<time_s>' per frame)");
  }
  if (times.empty()) throw FormatError(source, "no frames after the header 'frame,time_s'");
  return times;
}

std::vector<double> ReadTimestampsCsv(const std::filesystem::path& file) {
  return ParseTimestampsCsv(ReadFile(file), file.string());
}

}  // namespace hair4d
