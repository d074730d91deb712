// Stream synchronisation (docs/FORMATS.md, "Timestamps"): which frame of each
// camera's stream makes each output frame of a capture, from the streams' frame
// times alone. Pure functions: no files, no decoding (CaptureReader,
// capture_reader.h, gathers the times and reads the frames).
//
// Times are in seconds on the rig clock: a frame's time in its stream
// (timestamps.csv, the video's presentation time, or frame / frame_rate_hz
// without either) plus the camera's rig.json time_offset_s. One period is
// 1 / frame_rate_hz. Frames are indexed from 0 in their stream ("source frame")
// and in the output ("output frame").
// - Every camera has timestamps: frames are matched by time. A frame less than
//   half a period after the previous one is a duplicate (skipped); a gap of 1.5
//   periods or more is reported as round(gap / period) - 1 dropped frames. All
//   streams are cut to their common span [latest first frame, earliest last
//   frame]; output frame k is the k-th time t = start + j / frame_rate_hz at
//   which every camera has a frame within half a period (the nearest one). Times
//   where a camera has no frame (it dropped one) are skipped in all views and
//   reported, so the views stay synchronised.
// - Otherwise (some camera has no timestamps): frames are matched by index;
//   every stream must have the same number of frames, and a stream whose
//   timestamps show a dropped or duplicated frame is refused (MismatchError
//   naming the camera and time), since matching by index would then pair images
//   of different times.
// In both cases timestamps that step by more than 25% away from 1 /
// frame_rate_hz (median step) are refused as not being in seconds of the rig.
//
// Errors: MismatchError naming the capture, or the stream and camera, and the
// reason.
#pragma once

#include <string>
#include <vector>

namespace hair4d {

// Where a stream's frame times come from.
enum class TimeSource {
  kNominal,            // no timestamps: frame / frame_rate_hz
  kTimestampsFile,     // <camera>/timestamps.csv
  kVideoPresentation,  // the video container's per-frame presentation times
};

// One stream's frame times before synchronisation (input of SynchronizeStreams).
struct StreamTimes {
  std::string camera;   // camera name, for messages and the summary
  std::string subject;  // file or folder that messages name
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
  int frame_count = 0;        // frames in the stream
  double first_time_s = 0.0;  // rig time of the stream's first and last frame
  double last_time_s = 0.0;
  double offset_s = 0.0;
  std::vector<DroppedFrames> dropped;
  std::vector<DuplicatedFrame> duplicated;  // skipped
  int used_frames = 0;                      // source frames that are part of an output frame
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

// A video's frame times, chosen from its presentation times by ChooseVideoTimes.
struct VideoTimes {
  TimeSource source = TimeSource::kNominal;  // kVideoPresentation, or kNominal if unusable
  std::string source_text;                   // where the times come from, for the summary
  std::vector<double> time_s;  // per frame, on the stream's clock, s; empty for kNominal
  // Every step within 1% of the median step (or no usable times): a seek, which
  // derives the frame number from the time, lands on the right frame.
  bool uniform = true;
};

// Chooses a video's frame times from the presentation times decoded from it
// (`presentation_time_s`, s, one per frame). They are usable when there are at
// least two, all finite, >= 0 and never decreasing, and the last is after the
// first; otherwise the video has no timestamps (kNominal). When their median
// step is more than 25% away from 1 / frame_rate_hz but within 25% of
// 1 / video_fps (the container's rate, <= 0 when unknown), the file plays back
// at another rate than it recorded (as a high-speed camera's often does): the
// times are scaled by video_fps / frame_rate_hz. `file_name` names the video in
// source_text.
VideoTimes ChooseVideoTimes(const std::vector<double>& presentation_time_s, double video_fps,
                            double frame_rate_hz, const std::string& file_name);

}  // namespace hair4d
