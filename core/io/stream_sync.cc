#include "core/io/stream_sync.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "core/io/internal/capture_messages.h"
#include "core/util/error.h"
#include "core/util/statistics.h"

namespace hair4d {
using internal::CameraText;
using internal::Plural;

namespace {

// A frame less than this many periods after the previous one is a duplicate.
constexpr double kDuplicateBelowPeriods = 0.5;
// A step of at least this many periods means dropped frames.
constexpr double kDropFromPeriods = 1.5;
// Median step of a stream's timestamps may differ from 1 / frame_rate_hz by this share.
constexpr double kMaxRateMismatch = 0.25;
// Fewer steps than this are too few for a median.
constexpr int kMinStepsForRateCheck = 3;
// Largest |rig time| (a time plus the camera's offset): twice the largest
// timestamp (|time_s| <= 1e9, timestamps_csv.h).
constexpr double kMaxAbsRigTime_s = 2e9;
// Largest slot index (periods from the span start); keeps integer conversions exact.
constexpr double kMaxSlots = 1e15;
// Steps of a video's presentation times within this share of the median count as uniform.
constexpr double kUniformStepTolerance = 0.01;
// Dropped, duplicated and skipped entries listed in the summary before "...".
constexpr size_t kMaxListed = 5;

std::string Fmt(double x) {
  std::ostringstream out;
  out.precision(6);
  out << x;
  return out.str();
}

// Fixed-point seconds with enough decimals to tell frames at `frame_rate_hz` apart.
std::string Seconds(double t, double frame_rate_hz) {
  int decimals = 3;
  if (frame_rate_hz > 0 && std::isfinite(frame_rate_hz)) {
    decimals = std::clamp(static_cast<int>(std::ceil(std::log10(frame_rate_hz))) + 1, 3, 9);
  }
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, t);
  return buffer;
}

std::string SignedSeconds(double t, double frame_rate_hz) {
  return (t >= 0 ? "+" : "") + Seconds(t, frame_rate_hz);
}

std::string CameraList(const std::vector<std::string>& cameras) {
  std::string out;
  for (size_t i = 0; i < cameras.size(); ++i) {
    out += (i == 0 ? "" : i + 1 == cameras.size() ? " and " : ", ") + cameras[i];
  }
  return out;
}

double Median(std::vector<double> values) { return Quantile(values, 0.5); }  // upper middle

std::vector<double> Steps(const std::vector<double>& times) {
  std::vector<double> steps;
  for (size_t i = 1; i < times.size(); ++i) steps.push_back(times[i] - times[i - 1]);
  return steps;
}

// One stream's rig times, the frames kept after dropping duplicates, and its summary.
struct StreamAnalysis {
  std::vector<double> rig_time_s;  // per source frame
  std::vector<int> kept;           // source frames, increasing time
  StreamTiming timing;
};

StreamAnalysis AnalyseStream(const StreamTimes& stream, double frame_rate_hz) {
  const double period_s = 1.0 / frame_rate_hz;
  const bool timed = stream.source != TimeSource::kNominal;
  const std::string subject = stream.subject + ": " + CameraText(stream.camera);
  if (stream.frame_count <= 0) throw MismatchError(subject, "the stream has no frames");
  if (timed && stream.time_s.size() != static_cast<size_t>(stream.frame_count)) {
    throw MismatchError(subject, std::to_string(stream.time_s.size()) + " times for " +
                                     Plural(stream.frame_count, "frame", "frames"));
  }
  StreamAnalysis a;
  StreamTiming& timing = a.timing;
  timing.camera = stream.camera;
  timing.source = stream.source;
  timing.source_text = stream.source_text;
  timing.frame_count = stream.frame_count;
  timing.offset_s = stream.offset_s;
  a.rig_time_s.resize(static_cast<size_t>(stream.frame_count));
  for (int i = 0; i < stream.frame_count; ++i) {
    const double t =
        (timed ? stream.time_s[static_cast<size_t>(i)] : i / frame_rate_hz) + stream.offset_s;
    if (!std::isfinite(t) || std::abs(t) > kMaxAbsRigTime_s) {
      throw MismatchError(subject, "frame " + std::to_string(i) +
                                       ": time is not finite or out "
                                       "of range (|time| > 2e9 s)");
    }
    if (i > 0 && t < a.rig_time_s[static_cast<size_t>(i) - 1]) {
      throw MismatchError(
          subject, "frame " + std::to_string(i) + ": time goes backwards (" +
                       Seconds(t, frame_rate_hz) + " s after " +
                       Seconds(a.rig_time_s[static_cast<size_t>(i) - 1], frame_rate_hz) + " s)");
    }
    a.rig_time_s[static_cast<size_t>(i)] = t;
  }
  timing.first_time_s = a.rig_time_s.front();
  timing.last_time_s = a.rig_time_s.back();

  if (timed && stream.frame_count > kMinStepsForRateCheck) {
    const double median_s = Median(Steps(a.rig_time_s));
    if (std::abs(median_s * frame_rate_hz - 1.0) > kMaxRateMismatch) {
      throw MismatchError(subject,
                          "its times step by " + Seconds(median_s, frame_rate_hz) + " s (median, " +
                              stream.source_text + "), but rig.json's frame_rate_hz " +
                              Fmt(frame_rate_hz) + " means " + Seconds(period_s, frame_rate_hz) +
                              " s per frame; are the times in seconds and the rate right?");
    }
  }

  a.kept.push_back(0);
  for (int i = 1; i < stream.frame_count; ++i) {
    const int previous = a.kept.back();
    const double step_periods =
        (a.rig_time_s[static_cast<size_t>(i)] - a.rig_time_s[static_cast<size_t>(previous)]) *
        frame_rate_hz;
    if (step_periods < kDuplicateBelowPeriods) {
      timing.duplicated.push_back({i, a.rig_time_s[static_cast<size_t>(i)]});
      continue;
    }
    if (step_periods >= kDropFromPeriods) {
      const double missing = std::min(std::round(step_periods) - 1.0, kMaxSlots);
      timing.dropped.push_back(
          {previous, a.rig_time_s[static_cast<size_t>(previous)], static_cast<long long>(missing)});
    }
    a.kept.push_back(i);
  }
  return a;
}

std::string DroppedText(const DroppedFrames& d, double frame_rate_hz) {
  return Plural(d.count, "frame", "frames") + " after frame " + std::to_string(d.after_frame) +
         " at " + Seconds(d.time_s, frame_rate_hz) + " s";
}

std::string DuplicatedText(const DuplicatedFrame& d, double frame_rate_hz) {
  return "frame " + std::to_string(d.frame) + " at " + Seconds(d.time_s, frame_rate_hz) + " s";
}

// Index matching: equal frame counts, and no timestamped stream may have dropped or
// duplicated frames (index k would then pair images of different times).
CaptureTiming SynchronizeByIndex(const std::vector<StreamTimes>& streams,
                                 std::vector<StreamAnalysis>& analyses, double frame_rate_hz,
                                 const std::string& capture) {
  const int frames = streams.front().frame_count;
  std::vector<std::string> untimed;
  for (const StreamTimes& s : streams) {
    if (s.frame_count != frames) {
      throw MismatchError(capture, "unsynchronized streams: frame counts differ (" + s.camera +
                                       ": " + std::to_string(s.frame_count) + ", " +
                                       streams.front().camera + ": " + std::to_string(frames) +
                                       ")");
    }
    if (s.source == TimeSource::kNominal) untimed.push_back("'" + s.camera + "'");
  }
  for (size_t c = 0; c < streams.size(); ++c) {
    const StreamTiming& t = analyses[c].timing;
    if (t.dropped.empty() && t.duplicated.empty()) continue;
    const std::string what =
        !t.dropped.empty()
            ? Plural(t.dropped.front().count, "dropped frame", "dropped frames") + " after frame " +
                  std::to_string(t.dropped.front().after_frame) + " (at " +
                  Seconds(t.dropped.front().time_s, frame_rate_hz) + " s)"
            : "a duplicated frame " + std::to_string(t.duplicated.front().frame) + " (at " +
                  Seconds(t.duplicated.front().time_s, frame_rate_hz) + " s)";
    throw MismatchError(streams[c].subject + ": " + CameraText(streams[c].camera),
                        "its times (" + t.source_text + ") show " + what +
                            "; frames cannot be matched by time because " +
                            (untimed.size() == 1 ? "camera " : "cameras ") + CameraList(untimed) +
                            (untimed.size() == 1 ? " has" : " have") +
                            " no timestamps (give every camera timestamps: "
                            "<camera>/timestamps.csv or a video, see docs/FORMATS.md)");
  }
  CaptureTiming timing;
  timing.by_time = false;
  timing.camera_count = static_cast<int>(streams.size());
  for (StreamAnalysis& a : analyses) {
    a.timing.used_frames = frames;
    a.timing.first_used_frame = 0;
    a.timing.last_used_frame = frames - 1;
    timing.streams.push_back(a.timing);
  }
  timing.frame_time_s.resize(static_cast<size_t>(frames));
  timing.source_frames.resize(static_cast<size_t>(frames) * streams.size());
  for (int f = 0; f < frames; ++f) {
    timing.frame_time_s[static_cast<size_t>(f)] = f / frame_rate_hz;
    for (size_t c = 0; c < streams.size(); ++c) {
      timing.source_frames[static_cast<size_t>(f) * streams.size() + c] = f;
    }
  }
  timing.start_s = timing.frame_time_s.front();
  timing.end_s = timing.frame_time_s.back();
  return timing;
}

CaptureTiming SynchronizeByTime(const std::vector<StreamTimes>& streams,
                                std::vector<StreamAnalysis>& analyses, double frame_rate_hz,
                                const std::string& capture) {
  const size_t cameras = streams.size();
  double start_s = -std::numeric_limits<double>::infinity();
  double end_s = std::numeric_limits<double>::infinity();
  for (const StreamAnalysis& a : analyses) {
    start_s = std::max(start_s, a.rig_time_s[static_cast<size_t>(a.kept.front())]);
    end_s = std::min(end_s, a.rig_time_s[static_cast<size_t>(a.kept.back())]);
  }
  const double span_periods = (end_s - start_s) * frame_rate_hz;
  if (span_periods < -kDuplicateBelowPeriods) {
    std::string spans;
    for (const StreamAnalysis& a : analyses) {
      spans += (spans.empty() ? "" : ", ") + a.timing.camera + " " +
               Seconds(a.timing.first_time_s, frame_rate_hz) + ".." +
               Seconds(a.timing.last_time_s, frame_rate_hz) + " s";
    }
    throw MismatchError(capture, "unsynchronized streams: no common time span (" + spans +
                                     "; times from the timestamps plus rig.json time_offset_s)");
  }
  if (span_periods > kMaxSlots) {
    throw MismatchError(capture, "unsynchronized streams: the common time span " +
                                     Seconds(start_s, frame_rate_hz) + ".." +
                                     Seconds(end_s, frame_rate_hz) + " s is too long");
  }
  const long long last_slot = std::max(0LL, std::llround(span_periods));

  // Every kept frame inside the span goes to its nearest slot start + k / rate.
  struct Entry {
    long long slot;
    size_t camera;
    int frame;
    double distance;  // from the slot time, in periods
  };
  std::vector<Entry> entries;
  for (size_t c = 0; c < cameras; ++c) {
    const StreamAnalysis& a = analyses[c];
    for (const int frame : a.kept) {
      const double x = (a.rig_time_s[static_cast<size_t>(frame)] - start_s) * frame_rate_hz;
      if (x < -kDuplicateBelowPeriods || x > static_cast<double>(last_slot) + 0.5) continue;
      const long long slot = std::clamp(std::llround(x), 0LL, last_slot);
      entries.push_back({slot, c, frame, std::abs(x - static_cast<double>(slot))});
    }
  }
  std::sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) {
    if (a.slot != b.slot) return a.slot < b.slot;
    if (a.camera != b.camera) return a.camera < b.camera;
    return a.distance < b.distance;
  });

  CaptureTiming timing;
  timing.by_time = true;
  timing.camera_count = static_cast<int>(cameras);
  timing.start_s = start_s;
  timing.end_s = end_s;
  std::vector<int> used(cameras, 0), first_used(cameras, -1), last_used(cameras, -1);
  std::vector<int> chosen(cameras);
  for (size_t i = 0; i < entries.size();) {
    const long long slot = entries[i].slot;
    std::fill(chosen.begin(), chosen.end(), -1);
    for (; i < entries.size() && entries[i].slot == slot; ++i) {
      if (chosen[entries[i].camera] < 0) chosen[entries[i].camera] = entries[i].frame;
    }
    const double slot_time_s = start_s + static_cast<double>(slot) / frame_rate_hz;
    std::vector<std::string> missing;
    for (size_t c = 0; c < cameras; ++c) {
      if (chosen[c] < 0) missing.push_back(streams[c].camera);
    }
    if (!missing.empty()) {
      timing.skipped.push_back({slot_time_s, missing});
      continue;
    }
    timing.frame_time_s.push_back(slot_time_s);
    for (size_t c = 0; c < cameras; ++c) {
      timing.source_frames.push_back(chosen[c]);
      ++used[c];
      if (first_used[c] < 0) first_used[c] = chosen[c];
      last_used[c] = chosen[c];
    }
  }
  if (timing.frame_time_s.empty()) {
    throw MismatchError(capture, "unsynchronized streams: in the common time span " +
                                     Seconds(start_s, frame_rate_hz) + ".." +
                                     Seconds(end_s, frame_rate_hz) +
                                     " s there is no time at which every camera has a frame");
  }
  for (size_t c = 0; c < cameras; ++c) {
    StreamTiming t = analyses[c].timing;
    t.used_frames = used[c];
    t.first_used_frame = first_used[c];
    t.last_used_frame = last_used[c];
    timing.streams.push_back(std::move(t));
  }
  return timing;
}

}  // namespace

int StreamTiming::DroppedCount() const {
  long long n = 0;
  for (const DroppedFrames& d : dropped) n += d.count;
  return static_cast<int>(std::min<long long>(n, std::numeric_limits<int>::max()));
}

CaptureTiming SynchronizeStreams(const std::vector<StreamTimes>& streams, double frame_rate_hz,
                                 const std::string& capture) {
  if (streams.empty()) throw MismatchError(capture, "no streams");
  if (!std::isfinite(frame_rate_hz) || frame_rate_hz <= 0) {
    throw MismatchError(capture, "frame rate must be > 0 (got " + Fmt(frame_rate_hz) + ")");
  }
  std::vector<StreamAnalysis> analyses;
  bool all_timed = true;
  for (const StreamTimes& stream : streams) {
    analyses.push_back(AnalyseStream(stream, frame_rate_hz));
    all_timed = all_timed && stream.source != TimeSource::kNominal;
  }
  return all_timed ? SynchronizeByTime(streams, analyses, frame_rate_hz, capture)
                   : SynchronizeByIndex(streams, analyses, frame_rate_hz, capture);
}

std::string DescribeTiming(const CaptureTiming& timing, double frame_rate_hz) {
  const double rate = frame_rate_hz;
  std::ostringstream out;
  std::vector<std::string> untimed;
  for (const StreamTiming& s : timing.streams) {
    out << "  " << s.camera << " times: " << s.source_text << "; "
        << Plural(s.frame_count, "frame", "frames") << ", " << Seconds(s.first_time_s, rate) << ".."
        << Seconds(s.last_time_s, rate) << " s, offset " << SignedSeconds(s.offset_s, rate) << " s";
    if (s.source == TimeSource::kNominal) {
      untimed.push_back(s.camera);
    } else {
      out << "; " << s.DroppedCount() << " dropped";
      for (size_t i = 0; i < s.dropped.size() && i < kMaxListed; ++i) {
        out << (i == 0 ? " (" : "; ") << DroppedText(s.dropped[i], rate);
      }
      if (s.dropped.size() > kMaxListed) out << "; ...";
      if (!s.dropped.empty()) out << ")";
      out << ", " << s.duplicated.size() << " duplicated";
      for (size_t i = 0; i < s.duplicated.size() && i < kMaxListed; ++i) {
        out << (i == 0 ? " (skipped: " : "; ") << DuplicatedText(s.duplicated[i], rate);
      }
      if (s.duplicated.size() > kMaxListed) out << "; ...";
      if (!s.duplicated.empty()) out << ")";
    }
    out << "; used " << s.used_frames << " of " << s.frame_count << " (frames "
        << s.first_used_frame << ".." << s.last_used_frame << ")\n";
  }
  if (timing.by_time) {
    out << "  synchronised by time: common span " << Seconds(timing.start_s, rate) << ".."
        << Seconds(timing.end_s, rate) << " s, " << Plural(timing.frame_count(), "frame", "frames")
        << " used";
    if (timing.skipped.empty()) {
      out << ", no time skipped";
    } else {
      out << ", " << Plural(static_cast<long long>(timing.skipped.size()), "time", "times")
          << " skipped because a camera has no frame there";
      for (size_t i = 0; i < timing.skipped.size() && i < kMaxListed; ++i) {
        out << (i == 0 ? " (" : "; ") << Seconds(timing.skipped[i].time_s, rate)
            << " s: no frame from " << CameraList(timing.skipped[i].missing_cameras);
      }
      if (timing.skipped.size() > kMaxListed) out << "; ...";
      out << ")";
    }
    out << "\n";
  } else {
    out << "  synchronised by frame index ("
        << (untimed.size() == timing.streams.size()
                ? std::string("no timestamps")
                : CameraList(untimed) + (untimed.size() == 1 ? " has" : " have") + " no timestamps")
        << "): " << Plural(timing.frame_count(), "frame", "frames") << " used, time = frame / "
        << Fmt(rate) << " fps + offset\n";
  }
  return out.str();
}

VideoTimes ChooseVideoTimes(const std::vector<double>& presentation_time_s, double video_fps,
                            double frame_rate_hz, const std::string& file_name) {
  const std::vector<double>& pts = presentation_time_s;
  VideoTimes times;
  bool usable = pts.size() >= 2;
  for (size_t i = 0; usable && i < pts.size(); ++i) {
    usable = std::isfinite(pts[i]) && pts[i] >= 0 && (i == 0 || pts[i] >= pts[i - 1]);
  }
  usable = usable && pts.back() > pts.front();
  if (!usable) {
    times.source = TimeSource::kNominal;
    times.source_text = pts.size() < 2
                            ? "none (a single frame)"
                            : "none (" + file_name + " has no usable presentation times)";
    return times;
  }
  const std::vector<double> steps = Steps(pts);
  const double median_s = Median(steps);
  times.uniform = std::all_of(steps.begin(), steps.end(), [&](double step) {
    return std::abs(step - median_s) <= kUniformStepTolerance * median_s;
  });
  double scale = 1.0;
  times.source = TimeSource::kVideoPresentation;
  times.source_text = "presentation times of " + file_name;
  if (std::abs(median_s * frame_rate_hz - 1.0) > kMaxRateMismatch && video_fps > 0 &&
      std::abs(median_s * video_fps - 1.0) <= kMaxRateMismatch) {
    // A high-speed camera's file often plays back slower than it recorded.
    scale = video_fps / frame_rate_hz;
    times.source_text += " scaled by " + Fmt(video_fps) + "/" + Fmt(frame_rate_hz) +
                         " (the file plays at " + Fmt(video_fps) + " fps)";
  }
  times.time_s.resize(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) times.time_s[i] = pts[i] * scale;
  return times;
}

}  // namespace hair4d
