// Finds the streams of a capture folder (DESIGN.md, "Folders") from file names
// alone: for each camera of rig.json its image folder or video file, the
// folder's optional timestamps.csv, and the camera's optional mask folder.
//
//   <capture>/<camera>/<frame:06d>.png   (or .jpg), frames numbered from 0, or
//   <capture>/<camera>.{mp4,avi,mkv,mov}  one video per camera
//   <capture>/<camera>/timestamps.csv    optional frame times of an image folder
//   <capture>/masks/<camera>/<frame:06d>.png   optional; one per frame of the
//                                        camera's stream, for every camera
//
// A camera has exactly one stream. The frame files of a folder have one
// extension and are numbered 0..n-1 without gaps; files of other extensions and
// images whose names are not all digits (previews, notes) are ignored. Nothing is
// decoded here: image sizes, video frame counts and timestamps are checked by
// CaptureReader (capture_reader.h) and the timestamps CSV reader
// (timestamps_csv.h).
//
// Errors: IoError (no stream, no frames, a missing frame file, a folder that
// cannot be listed, no mask folder for a camera), FormatError (a camera name
// that is not a plain folder name, more than one stream, badly named frame
// files, mixed extensions), MismatchError (mask frames that do not match the
// stream's). Messages name the file or folder and the camera.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace hair4d {

enum class StreamKind { kImageFolder, kVideo };

// File name of an image folder's optional frame times (timestamps_csv.h).
inline constexpr char kTimestampsFileName[] = "timestamps.csv";

// The frame files of one folder: <folder>/%06d<extension>, frames 0..frame_count-1.
struct FrameFolder {
  std::filesystem::path folder;
  std::string extension;  // ".png" or ".jpg" (masks: ".png")
  int frame_count = 0;    // >= 1
};

// One camera's stream as found on disk.
struct StreamLocation {
  StreamKind kind = StreamKind::kImageFolder;
  std::filesystem::path path;  // <capture>/<camera> (folder) or <capture>/<camera>.<ext> (video)
  FrameFolder frames;          // an image folder's frame files; empty for a video, whose
                               // frames are counted by decoding it
  std::filesystem::path timestamps_file;  // <folder>/timestamps.csv if it exists, else empty
};

// Lists the frame files <folder>/%06d<ext> with one of `extensions` (each with
// its dot); requires exactly one of them in use and frames 0..n-1. `camera`
// names the camera in messages.
FrameFolder ScanFrameFolder(const std::filesystem::path& folder, const std::string& camera,
                            const std::vector<std::string>& extensions);

// Finds the one stream of camera `camera` (its rig.json name) in `capture_dir`:
// the folder <camera>/ with .png or .jpg frames, or one video <camera>.{mp4,avi,
// mkv,mov}.
StreamLocation FindCameraStream(const std::filesystem::path& capture_dir,
                                const std::string& camera);

// True when <capture_dir>/masks/ exists: then every camera needs masks.
bool HasMasks(const std::filesystem::path& capture_dir);

// Lists camera `camera`'s mask frames <capture_dir>/masks/<camera>/%06d.png and
// checks that there is one per frame of its stream (`stream_frame_count`).
FrameFolder FindCameraMasks(const std::filesystem::path& capture_dir, const std::string& camera,
                            int stream_frame_count);

}  // namespace hair4d
