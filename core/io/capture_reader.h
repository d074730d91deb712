// Reads a capture folder frame by frame: rig.json, one stream per camera and
// optional hair masks (DESIGN.md, "Folders"):
//
//   <capture>/rig.json
//   <capture>/<camera>/<frame:06d>.png   (or .jpg), frames numbered from 0, or
//   <capture>/<camera>.{mp4,avi,mkv,mov}  one video per camera (OpenCV + FFmpeg)
//   <capture>/<camera>/timestamps.csv    optional frame times of an image folder
//   <capture>/masks/<camera>/<frame:06d>.png   optional; non-zero = hair, one per
//                                        frame of the camera's stream
//
// Open() checks the whole capture before any frame is processed: every camera
// has exactly one stream, frame numbering has no gaps, and the first frame of
// each stream has the rig's image size. Videos are decoded once on open to count
// their frames (the container's frame count is not trusted, so a truncated video
// is reported, naming the camera and frame) and to read their presentation times.
// Read() then checks every image it decodes. Memory holds one FrameSet at a time.
//
// Synchronisation (docs/FORMATS.md, "Timestamps"). Times are in seconds on the
// rig clock: a frame's time in its stream (timestamps.csv, the video's
// presentation time, or frame / frame_rate_hz without either) plus the camera's
// rig.json time_offset_s.
// - Every camera has timestamps: frames are matched by time. A frame less than
//   half a frame period after the previous one is a duplicate (skipped); a gap of
//   1.5 periods or more is reported as round(gap / period) - 1 dropped frames.
//   All streams are cut to their common span [latest first frame, earliest last
//   frame]; output frame k is the k-th time t = start + j / frame_rate_hz at which
//   every camera has a frame within half a period (the nearest one). Times where a
//   camera has no frame (it dropped one) are skipped in all views and reported, so
//   the views stay synchronised.
// - Otherwise (some camera has no timestamps): frames are matched by index, as
//   without timestamps; every stream must have the same number of frames, and a
//   stream whose timestamps show a dropped or duplicated frame is refused
//   (MismatchError naming the camera and time), since matching by index would
//   then pair images of different times.
// In both cases timestamps that step by more than 25% away from 1 /
// frame_rate_hz (median step) are refused as not being in seconds of the rig.
// Describe() prints what was used.
//
// Errors: IoError (missing rig, stream or frame file), FormatError (undecodable
// image or video, ambiguous streams, malformed timestamps.csv: "<file>:<line>"),
// MismatchError (frame counts, image sizes or times that disagree with each
// other or with rig.json), OptionsError (frame index out of range). Messages
// name the file or camera.
#pragma once

#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/geometry/rig.h"

namespace hair4d {

// The images of all cameras at one frame index, in rig order.
struct FrameSet {
  int frame = 0;                // output frame index, 0 <= frame < frame_count()
  std::vector<cv::Mat> images;  // CV_8UC3, BGR, rig width x height, one per camera
  std::vector<cv::Mat> masks;   // CV_8U, 255 = hair, 0 = not; empty when there are no masks
  std::vector<double> time_s;   // rig time of each camera's image, s: its timestamp (or
                                // frame / frame_rate_hz) + the camera's time_offset_s
  std::vector<int> source_frames;  // frame index of each camera's image in its stream
  double sync_time_s = 0.0;     // time the views were matched at (frame / frame_rate_hz
                                // when matched by index)
};

enum class StreamKind { kImageFolder, kVideo };

// Where a stream's frame times come from.
enum class TimeSource {
  kNominal,            // no timestamps: frame / frame_rate_hz
  kTimestampsFile,     // <camera>/timestamps.csv
  kVideoPresentation,  // the video container's per-frame presentation times
};

// One stream's frame times before synchronisation (input of SynchronizeStreams).
struct StreamTimes {
  std::string camera;       // camera name, for messages and the summary
  std::string subject;      // file or folder that messages name
  TimeSource source = TimeSource::kNominal;
  std::string source_text;  // where the times come from, for the summary
  int frame_count = 0;
  std::vector<double> time_s;  // per frame, on the stream's clock, s; empty for kNominal
  double offset_s = 0.0;       // rig.json time_offset_s, added to every time
};

// `count` frames missing between source frame `after_frame` and the next one.
struct DroppedFrames {
  int after_frame = 0;
  double time_s = 0.0;  // rig time of after_frame
  long long count = 0;
};

// A source frame that repeats the previous one's time (less than half a period later).
struct DuplicatedFrame {
  int frame = 0;
  double time_s = 0.0;  // rig time
};

// What synchronisation did with one stream.
struct StreamTiming {
  std::string camera;
  TimeSource source = TimeSource::kNominal;
  std::string source_text;
  int frame_count = 0;  // frames in the stream
  double first_time_s = 0.0;  // rig time of the stream's first and last frame
  double last_time_s = 0.0;
  double offset_s = 0.0;
  std::vector<DroppedFrames> dropped;
  std::vector<DuplicatedFrame> duplicated;  // skipped
  int used_frames = 0;  // source frames that are part of an output frame
  int first_used_frame = 0;
  int last_used_frame = 0;
  int DroppedCount() const;
};

// A time in the common span at which some camera has no frame: skipped in all views.
struct SkippedTime {
  double time_s = 0.0;
  std::vector<std::string> missing_cameras;
};

// The result of synchronisation: which source frame of each camera makes each
// output frame, and what was dropped, duplicated, cut or skipped.
struct CaptureTiming {
  bool by_time = false;  // matched by time (every camera has timestamps), else by index
  double start_s = 0.0;  // time of the first and last output frame (the common span)
  double end_s = 0.0;
  int camera_count = 0;
  std::vector<StreamTiming> streams;
  std::vector<SkippedTime> skipped;
  std::vector<double> frame_time_s;  // per output frame: the time the views were matched at
  std::vector<int> source_frames;    // output frame f, camera c at [f * camera_count + c]

  int frame_count() const { return static_cast<int>(frame_time_s.size()); }
  int SourceFrame(int frame, int camera) const {
    return source_frames[static_cast<size_t>(frame) * camera_count + camera];
  }
};

// Parses a timestamps.csv: the header line "frame,time_s", then one line
// "<frame>,<time_s>" per frame, frames 0, 1, 2, ... in order, times finite,
// |time_s| <= 1e9, never decreasing (an equal time is a duplicated frame).
// Blank lines are ignored; CRLF line ends and spaces around fields are accepted.
// Returns time_s per frame. Throws FormatError "<source>:<line>: <reason>".
std::vector<double> ParseTimestampsCsv(const std::string& text, const std::string& source);

// Matches the streams' frames (rules above). `capture` names the capture in
// messages. Index matching requires equal frame counts (the caller reports a
// difference first). Throws MismatchError naming the camera and time when the
// streams cannot be synchronised.
CaptureTiming SynchronizeStreams(const std::vector<StreamTimes>& streams, double frame_rate_hz,
                                 const std::string& capture);

// The synchronisation summary: one line "  <camera> times: ..." per camera
// (source of its times, frames, rig time span, offset, dropped and duplicated
// frames, frames used), then one line with the matching (by time: common span,
// frames used, times skipped; or by index).
std::string DescribeTiming(const CaptureTiming& timing, double frame_rate_hz);

class CaptureReader {
 public:
  // Reads <capture_dir>/rig.json, finds and checks every camera's stream.
  static CaptureReader Open(const std::filesystem::path& capture_dir);

  CaptureReader(CaptureReader&&) noexcept;
  CaptureReader& operator=(CaptureReader&&) noexcept;
  ~CaptureReader();

  const Rig& rig() const;
  int frame_count() const;
  bool has_masks() const;
  const std::filesystem::path& capture_dir() const;
  // Kind and path (folder or video file) of camera `camera_index`'s stream.
  StreamKind stream_kind(int camera_index) const;
  const std::filesystem::path& stream_path(int camera_index) const;

  // How the streams were synchronised (frames used, dropped, duplicated, skipped).
  const CaptureTiming& timing() const;

  // All cameras' images (and masks) of output frame `frame`, 0 <= frame <
  // frame_count(). Sequential reads of videos decode forward; other orders seek.
  FrameSet Read(int frame);

  // Several lines: capture folder, camera count, frame count, frame rate, masks,
  // then one line per camera with its size and source, then DescribeTiming().
  std::string Describe() const;

 private:
  struct Impl;
  explicit CaptureReader(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace hair4d
