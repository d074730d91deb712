#include "core/io/stream_discovery.h"

#include <algorithm>
#include <cctype>
#include <map>
#include <set>
#include <system_error>

#include "core/io/internal/capture_messages.h"
#include "core/util/error.h"
#include "core/util/file_util.h"

namespace hair4d {
namespace fs = std::filesystem;
using internal::CameraText;

namespace {

const std::vector<std::string> kImageExtensions = {".png", ".jpg"};
const std::vector<std::string> kMaskExtensions = {".png"};
const std::vector<std::string> kVideoExtensions = {".mp4", ".avi", ".mkv", ".mov"};

bool AllDigits(const std::string& s) {
  return !s.empty() &&
         std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c) != 0; });
}

}  // namespace

FrameFolder ScanFrameFolder(const fs::path& folder, const std::string& camera,
                            const std::vector<std::string>& extensions) {
  std::map<std::string, std::set<int>> frames_by_extension;
  std::error_code ec;
  for (fs::directory_iterator it(folder, ec), end; it != end; it.increment(ec)) {
    if (ec) break;
    if (!it->is_regular_file(ec)) continue;
    const fs::path& file = it->path();
    const std::string extension = file.extension().string();
    if (std::find(extensions.begin(), extensions.end(), extension) == extensions.end()) continue;
    const std::string stem = file.stem().string();
    if (!AllDigits(stem)) continue;  // other images (previews, notes) are not frames
    if (stem.size() > 9) throw FormatError(file.string(), "frame number too large");
    const int frame = std::stoi(stem);
    if (FrameFileName(frame, extension) != file.filename().string()) {
      throw FormatError(file.string(), "frame file names must be %06d" + extension + " (" +
                                           FrameFileName(frame, extension) + ")");
    }
    frames_by_extension[extension].insert(frame);
  }
  if (ec) throw IoError(folder.string(), "cannot list folder: " + ec.message());
  if (frames_by_extension.empty()) {
    std::string names;
    for (const std::string& e : extensions) names += (names.empty() ? "" : " or ") + e;
    throw IoError(folder.string(), "no frames for " + CameraText(camera) + " (expected 000000" +
                                       names + ", 000001...)");
  }
  if (frames_by_extension.size() > 1) {
    throw FormatError(folder.string(), "mixes " + frames_by_extension.begin()->first + " and " +
                                           frames_by_extension.rbegin()->first +
                                           " frames; use one format per camera");
  }
  const auto& [extension, frames] = *frames_by_extension.begin();
  const int last = *frames.rbegin();
  int expected = 0;
  for (int frame : frames) {
    if (frame != expected) break;
    ++expected;
  }
  if (expected != last + 1) {
    throw IoError((folder / FrameFileName(expected, extension)).string(),
                  "frame " + std::to_string(expected) + " is missing (" + CameraText(camera) +
                      " has frames up to " + FrameFileName(last, extension) + ")");
  }
  return {folder, extension, last + 1};
}

StreamLocation FindCameraStream(const fs::path& capture_dir, const std::string& camera) {
  std::error_code ec;
  if (camera == "." || camera == ".." || camera == "masks" ||
      camera.find('/') != std::string::npos) {
    throw FormatError((capture_dir / "rig.json").string() + ": " + CameraText(camera),
                      "camera name must be a plain folder name (not 'masks', '.', '..', "
                      "or containing '/') to find its stream");
  }
  const fs::path folder = capture_dir / camera;
  std::vector<fs::path> videos;
  for (const std::string& extension : kVideoExtensions) {
    const fs::path video = capture_dir / (camera + extension);
    if (fs::is_regular_file(video, ec)) videos.push_back(video);
  }
  const bool has_folder = fs::is_directory(folder, ec);
  if (!has_folder && videos.empty()) {
    throw IoError(folder.string(), "no stream for " + CameraText(camera) + ": expected folder " +
                                       folder.string() +
                                       "/ with 000000.png, 000001.png, ... or a video " +
                                       (capture_dir / camera).string() + ".{mp4,avi,mkv,mov}");
  }
  if ((has_folder ? 1 : 0) + videos.size() > 1) {
    std::string found = has_folder ? folder.string() + "/" : "";
    for (const fs::path& v : videos) found += (found.empty() ? "" : ", ") + v.string();
    throw FormatError(capture_dir.string(),
                      CameraText(camera) + " has more than one stream (" + found + "); keep one");
  }
  StreamLocation stream;
  if (has_folder) {
    stream.kind = StreamKind::kImageFolder;
    stream.path = folder;
    stream.frames = ScanFrameFolder(folder, camera, kImageExtensions);
    const fs::path timestamps = folder / kTimestampsFileName;
    if (fs::exists(timestamps, ec)) stream.timestamps_file = timestamps;
  } else {
    stream.kind = StreamKind::kVideo;
    stream.path = videos.front();
  }
  return stream;
}

bool HasMasks(const fs::path& capture_dir) {
  std::error_code ec;
  return fs::is_directory(capture_dir / "masks", ec);
}

FrameFolder FindCameraMasks(const fs::path& capture_dir, const std::string& camera,
                            int stream_frame_count) {
  std::error_code ec;
  const fs::path folder = capture_dir / "masks" / camera;
  if (!fs::is_directory(folder, ec)) {
    throw IoError(folder.string(), "no masks for " + CameraText(camera) +
                                       " (masks/ exists, so every camera needs masks)");
  }
  const FrameFolder frames = ScanFrameFolder(folder, camera, kMaskExtensions);
  if (frames.frame_count != stream_frame_count) {
    throw MismatchError(folder.string(), std::to_string(frames.frame_count) + " mask frames, but " +
                                             CameraText(camera) + " has " +
                                             std::to_string(stream_frame_count) + " frames");
  }
  return frames;
}

}  // namespace hair4d
