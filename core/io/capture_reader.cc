#include "core/io/capture_reader.h"

#include <opencv2/videoio.hpp>
#include <sstream>
#include <utility>

#include "core/io/image_io.h"
#include "core/io/internal/capture_messages.h"
#include "core/io/rig_json.h"
#include "core/io/timestamps_csv.h"
#include "core/util/error.h"
#include "core/util/file_util.h"

namespace hair4d {
namespace fs = std::filesystem;
using internal::CameraText;
using internal::Plural;

namespace {

// Reading forward by decoding is cheaper than seeking for a few frames.
constexpr int kMaxForwardDecode = 8;

std::string SizeText(int width, int height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

void CheckSize(const cv::Mat& image, const Camera& camera, const std::string& subject) {
  if (image.cols != camera.width || image.rows != camera.height) {
    throw MismatchError(subject, "image is " + SizeText(image.cols, image.rows) + ", expected " +
                                     SizeText(camera.width, camera.height) + " (rig.json, " +
                                     CameraText(camera.name) + ")");
  }
}

std::unique_ptr<cv::VideoCapture> OpenVideo(const fs::path& path, const std::string& camera) {
  auto video = std::make_unique<cv::VideoCapture>();
  try {
    video->open(path.string(), cv::CAP_FFMPEG);
  } catch (const cv::Exception&) {
    video->release();
  }
  if (!video->isOpened()) {
    throw FormatError(path.string(), "cannot open video of " + CameraText(camera) +
                                         " (not a video FFmpeg can decode, or truncated)");
  }
  return video;
}

std::string FrameDecodeError(int frame) {
  return "frame " + std::to_string(frame) + ": cannot decode";
}

}  // namespace

struct CaptureReader::Impl {
  struct Stream {
    StreamKind kind = StreamKind::kImageFolder;
    fs::path path;          // folder or video file
    std::string extension;  // of folder frames
    int frame_count = 0;
    double video_fps = 0.0;
    std::unique_ptr<cv::VideoCapture> video;
    int next_frame = 0;  // frame the next video read returns
    // False when a video's presentation times are not uniform: OpenCV's seek
    // derives the frame number from the time, which is wrong after a dropped frame.
    bool seekable = true;
    std::vector<double> presentation_time_s;  // of video frames, as decoded on open
    fs::path mask_folder;
    StreamTimes times;
  };

  fs::path capture_dir;
  Rig rig;
  bool has_masks = false;
  std::vector<Stream> streams;
  CaptureTiming timing;

  // Counts the frames of a video by decoding all of them; checks the first
  // frame's size; leaves the video open at frame 0.
  void CountVideoFrames(Stream& stream, const Camera& camera) {
    stream.video = OpenVideo(stream.path, camera.name);
    const double announced = stream.video->get(cv::CAP_PROP_FRAME_COUNT);
    stream.video_fps = stream.video->get(cv::CAP_PROP_FPS);
    cv::Mat first;
    bool ok = false;
    try {
      ok = stream.video->read(first);
    } catch (const cv::Exception&) {
      ok = false;
    }
    if (!ok || first.empty()) {
      throw FormatError(stream.path.string(),
                        FrameDecodeError(0) + " (" + CameraText(camera.name) + ")");
    }
    CheckSize(first, camera, stream.path.string() + ": frame 0");
    stream.presentation_time_s.clear();
    stream.presentation_time_s.push_back(stream.video->get(cv::CAP_PROP_POS_MSEC) / 1000.0);
    int decoded = 1;
    try {
      while (stream.video->grab()) {
        ++decoded;
        stream.presentation_time_s.push_back(stream.video->get(cv::CAP_PROP_POS_MSEC) / 1000.0);
      }
    } catch (const cv::Exception&) {
      // A decoder failure ends the count like the end of the file; compared below.
    }
    if (announced > 0 && decoded < static_cast<int>(announced)) {
      throw FormatError(stream.path.string(),
                        FrameDecodeError(decoded) + " (" + CameraText(camera.name) +
                            ": the file announces " + std::to_string(static_cast<int>(announced)) +
                            " frames; truncated or corrupt?)");
    }
    stream.frame_count = decoded;
    stream.video = OpenVideo(stream.path, camera.name);
    stream.next_frame = 0;
  }

  cv::Mat ReadVideoFrame(Stream& stream, int frame, const Camera& camera) {
    const std::string subject = stream.path.string();
    if (stream.seekable &&
        (frame < stream.next_frame || frame > stream.next_frame + kMaxForwardDecode)) {
      bool sought = false;
      try {
        sought = stream.video->set(cv::CAP_PROP_POS_FRAMES, frame) &&
                 static_cast<int>(stream.video->get(cv::CAP_PROP_POS_FRAMES)) == frame;
      } catch (const cv::Exception&) {
        sought = false;
      }
      if (sought) {
        stream.next_frame = frame;
      } else if (frame < stream.next_frame) {
        // No reliable seek: start again and decode forward.
        stream.video = OpenVideo(stream.path, camera.name);
        stream.next_frame = 0;
      }
    } else if (!stream.seekable && frame < stream.next_frame) {
      stream.video = OpenVideo(stream.path, camera.name);
      stream.next_frame = 0;
    }
    cv::Mat image;
    bool ok = true;
    try {
      while (ok && stream.next_frame < frame) {
        ok = stream.video->grab();
        if (ok) ++stream.next_frame;
      }
      ok = ok && stream.video->read(image) && !image.empty();
    } catch (const cv::Exception&) {
      ok = false;
    }
    if (!ok) {
      const int failed_frame = stream.next_frame;
      // The decoder state is unknown now; start again on the next read.
      stream.video = OpenVideo(stream.path, camera.name);
      stream.next_frame = 0;
      throw FormatError(subject,
                        FrameDecodeError(failed_frame) + " (" + CameraText(camera.name) + ")");
    }
    ++stream.next_frame;
    if (image.type() != CV_8UC3) {
      throw FormatError(subject,
                        "frame " + std::to_string(frame) + ": decoded image is not 8-bit BGR");
    }
    CheckSize(image, camera, subject + ": frame " + std::to_string(frame));
    return image;
  }
};

CaptureReader::CaptureReader(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
CaptureReader::CaptureReader(CaptureReader&&) noexcept = default;
CaptureReader& CaptureReader::operator=(CaptureReader&&) noexcept = default;
CaptureReader::~CaptureReader() = default;

CaptureReader CaptureReader::Open(const fs::path& capture_dir) {
  std::error_code ec;
  if (!fs::is_directory(capture_dir, ec)) {
    throw IoError(capture_dir.string(),
                  fs::exists(capture_dir, ec) ? "not a folder" : "capture folder does not exist");
  }
  auto impl = std::make_unique<Impl>();
  impl->capture_dir = capture_dir;
  impl->rig = ReadRigJson(capture_dir / "rig.json");
  const Rig& rig = impl->rig;

  for (const Camera& camera : rig.cameras) {
    const StreamLocation location = FindCameraStream(capture_dir, camera.name);
    Impl::Stream stream;
    stream.kind = location.kind;
    stream.path = location.path;
    if (stream.kind == StreamKind::kImageFolder) {
      stream.extension = location.frames.extension;
      stream.frame_count = location.frames.frame_count;
      const fs::path first = stream.path / FrameFileName(0, stream.extension);
      CheckSize(ReadColorImage(first), camera, first.string());
      if (!location.timestamps_file.empty()) {
        const fs::path& timestamps = location.timestamps_file;
        stream.times.time_s = ReadTimestampsCsv(timestamps);
        if (stream.times.time_s.size() != static_cast<size_t>(stream.frame_count)) {
          throw MismatchError(timestamps.string(),
                              Plural(static_cast<long long>(stream.times.time_s.size()),
                                     "frame time", "frame times") +
                                  " for " + Plural(stream.frame_count, "frame", "frames") + " in " +
                                  camera.name + "/ (" + FrameFileName(0, stream.extension) + ".." +
                                  FrameFileName(stream.frame_count - 1, stream.extension) +
                                  "); give one line per frame file");
        }
        stream.times.source = TimeSource::kTimestampsFile;
        stream.times.source_text = camera.name + "/" + kTimestampsFileName;
      } else {
        stream.times.source = TimeSource::kNominal;
        stream.times.source_text = "none (no " + camera.name + "/" + kTimestampsFileName + ")";
      }
    } else {
      impl->CountVideoFrames(stream, camera);
      VideoTimes video_times = ChooseVideoTimes(stream.presentation_time_s, stream.video_fps,
                                                rig.frame_rate_hz, stream.path.filename().string());
      stream.times.source = video_times.source;
      stream.times.source_text = std::move(video_times.source_text);
      stream.times.time_s = std::move(video_times.time_s);
      stream.seekable = video_times.uniform;
    }
    stream.times.camera = camera.name;
    stream.times.subject = stream.path.string();
    stream.times.frame_count = stream.frame_count;
    stream.times.offset_s = camera.time_offset_s;
    impl->streams.push_back(std::move(stream));
  }

  bool all_timed = true;
  bool synchronized = true;
  for (const Impl::Stream& stream : impl->streams) {
    all_timed = all_timed && stream.times.source != TimeSource::kNominal;
    synchronized = synchronized && stream.frame_count == impl->streams.front().frame_count;
  }
  // Without timestamps for every camera, frames are matched by index.
  if (!all_timed && !synchronized) {
    std::string counts;
    for (size_t c = 0; c < impl->streams.size(); ++c) {
      const Impl::Stream& stream = impl->streams[c];
      counts += (c > 0 ? ", " : "") + rig.cameras[c].name + ": " +
                std::to_string(stream.frame_count) + " frames in " +
                stream.path.filename().string() +
                (stream.kind == StreamKind::kImageFolder ? "/" : "");
    }
    throw MismatchError(capture_dir.string(),
                        "unsynchronized streams: frame counts differ (" + counts + ")");
  }
  std::vector<StreamTimes> times;
  for (const Impl::Stream& stream : impl->streams) times.push_back(stream.times);
  impl->timing = SynchronizeStreams(times, rig.frame_rate_hz, capture_dir.string());

  impl->has_masks = HasMasks(capture_dir);
  if (impl->has_masks) {
    for (size_t c = 0; c < rig.cameras.size(); ++c) {
      const Camera& camera = rig.cameras[c];
      const FrameFolder masks =
          FindCameraMasks(capture_dir, camera.name, impl->streams[c].frame_count);
      const fs::path first = masks.folder / FrameFileName(0, ".png");
      CheckSize(ReadGrayImage(first), camera, first.string());
      impl->streams[c].mask_folder = masks.folder;
    }
  }
  return CaptureReader(std::move(impl));
}

const Rig& CaptureReader::rig() const { return impl_->rig; }
int CaptureReader::frame_count() const { return impl_->timing.frame_count(); }
const CaptureTiming& CaptureReader::timing() const { return impl_->timing; }
bool CaptureReader::has_masks() const { return impl_->has_masks; }
const fs::path& CaptureReader::capture_dir() const { return impl_->capture_dir; }
StreamKind CaptureReader::stream_kind(int camera_index) const {
  return impl_->streams.at(static_cast<size_t>(camera_index)).kind;
}
const fs::path& CaptureReader::stream_path(int camera_index) const {
  return impl_->streams.at(static_cast<size_t>(camera_index)).path;
}

FrameSet CaptureReader::Read(int frame) {
  const CaptureTiming& timing = impl_->timing;
  const int frame_count = timing.frame_count();
  if (frame < 0 || frame >= frame_count) {
    throw OptionsError(impl_->capture_dir.string(),
                       "frame " + std::to_string(frame) + " is out of range (the capture has " +
                           std::to_string(frame_count) + " frames, 0.." +
                           std::to_string(frame_count - 1) + ")");
  }
  FrameSet set;
  set.frame = frame;
  set.sync_time_s = timing.frame_time_s[static_cast<size_t>(frame)];
  for (size_t c = 0; c < impl_->streams.size(); ++c) {
    Impl::Stream& stream = impl_->streams[c];
    const Camera& camera = impl_->rig.cameras[c];
    const int source = timing.SourceFrame(frame, static_cast<int>(c));
    if (stream.kind == StreamKind::kImageFolder) {
      const fs::path file = stream.path / FrameFileName(source, stream.extension);
      cv::Mat image = ReadColorImage(file);
      CheckSize(image, camera, file.string());
      set.images.push_back(image);
    } else {
      set.images.push_back(impl_->ReadVideoFrame(stream, source, camera));
    }
    if (impl_->has_masks) {
      const fs::path file = stream.mask_folder / FrameFileName(source, ".png");
      const cv::Mat mask = ReadGrayImage(file);
      CheckSize(mask, camera, file.string());
      set.masks.push_back(mask != 0);
    }
    const StreamTimes& times = stream.times;
    set.time_s.push_back(times.source == TimeSource::kNominal
                             ? impl_->rig.FrameTime(static_cast<int>(c), source)
                             : times.time_s[static_cast<size_t>(source)] + times.offset_s);
    set.source_frames.push_back(source);
  }
  return set;
}

std::string CaptureReader::Describe() const {
  std::ostringstream out;
  const int frame_count = impl_->timing.frame_count();
  out << "capture " << impl_->capture_dir.string() << ": " << impl_->rig.cameras.size()
      << (impl_->rig.cameras.size() == 1 ? " camera, " : " cameras, ") << frame_count
      << (frame_count == 1 ? " frame" : " frames") << " at " << impl_->rig.frame_rate_hz << " fps ("
      << frame_count / impl_->rig.frame_rate_hz
      << " s), masks: " << (impl_->has_masks ? "yes" : "no") << "\n";
  for (size_t c = 0; c < impl_->streams.size(); ++c) {
    const Impl::Stream& stream = impl_->streams[c];
    const Camera& camera = impl_->rig.cameras[c];
    out << "  " << camera.name << ": " << SizeText(camera.width, camera.height) << ", ";
    if (stream.kind == StreamKind::kImageFolder) {
      out << "image folder " << stream.path.filename().string() << "/ ("
          << stream.extension.substr(1) << ")";
    } else {
      out << "video " << stream.path.filename().string() << " (" << stream.video_fps
          << " fps in file)";
    }
    out << "\n";
  }
  out << DescribeTiming(impl_->timing, impl_->rig.frame_rate_hz);
  return out.str();
}

}  // namespace hair4d
