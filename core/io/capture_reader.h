// Reads a capture folder frame by frame: rig.json, one stream per camera and
// optional hair masks (DESIGN.md, "Folders"; stream_discovery.h lists the
// layout):
//
//   <capture>/rig.json
//   <capture>/<camera>/<frame:06d>.png   (or .jpg), frames numbered from 0, or
//   <capture>/<camera>.{mp4,avi,mkv,mov}  one video per camera (OpenCV + FFmpeg)
//   <capture>/<camera>/timestamps.csv    optional frame times of an image folder
//   <capture>/masks/<camera>/<frame:06d>.png   optional; non-zero = hair, one per
//                                        frame of the camera's stream
//
// Open() checks the whole capture before any frame is processed: every camera
// has exactly one stream, frame numbering has no gaps (stream_discovery.h), the
// first frame of each stream has the rig's image size, and a timestamps.csv
// (timestamps_csv.h) has one line per frame file. Videos are decoded once on
// open to count their frames (the container's frame count is not trusted, so a
// truncated video is reported, naming the camera and frame) and to read their
// presentation times. The streams are then synchronised (stream_sync.h): by time
// when every camera has timestamps, else by frame index, which needs the same
// number of frames in every stream. Read() then checks every image it decodes.
// Memory holds one FrameSet at a time. Describe() prints what was used.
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
#include "core/io/stream_discovery.h"
#include "core/io/stream_sync.h"

namespace hair4d {

// The images of all cameras at one frame index, in rig order.
struct FrameSet {
  int frame = 0;                   // output frame index, 0 <= frame < frame_count()
  std::vector<cv::Mat> images;     // CV_8UC3, BGR, rig width x height, one per camera
  std::vector<cv::Mat> masks;      // CV_8U, 255 = hair, 0 = not; empty when there are no masks
  std::vector<double> time_s;      // rig time of each camera's image, s: its timestamp (or
                                   // frame / frame_rate_hz) + the camera's time_offset_s
  std::vector<int> source_frames;  // frame index of each camera's image in its stream
  double sync_time_s = 0.0;        // time the views were matched at (frame / frame_rate_hz
                                   // when matched by index)
};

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
