#include "core/calib/calibration_io.h"

#include <algorithm>
#include <cassert>
#include <cctype>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/io/image_io.h"
#include "core/util/error.h"
#include "core/util/file_util.h"

namespace hair4d::calib {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const std::vector<std::string> kVideoExtensions = {".mp4", ".avi"};

// Frame index of a "%06d.png" name, or -1.
int FrameIndexOf(const fs::path& file) {
  const std::string name = file.filename().string();
  if (name.size() != 10 || file.extension() != ".png") return -1;
  for (int i = 0; i < 6; ++i) {
    if (!std::isdigit(static_cast<unsigned char>(name[i]))) return -1;
  }
  return std::stoi(name.substr(0, 6));
}

std::vector<int> FrameIndices(const fs::path& folder) {
  std::vector<int> frames;
  for (const auto& entry : fs::directory_iterator(folder)) {
    if (!entry.is_regular_file()) continue;
    const int frame = FrameIndexOf(entry.path());
    if (frame >= 0) frames.push_back(frame);
  }
  std::sort(frames.begin(), frames.end());
  return frames;
}

int VideoFrameCount(const fs::path& path) {
  cv::VideoCapture capture(path.string());
  if (!capture.isOpened()) throw IoError(path.string(), "cannot open the video");
  return std::max(0, static_cast<int>(capture.get(cv::CAP_PROP_FRAME_COUNT)));
}

CameraStream StreamOf(const fs::path& dir, const std::string& camera) {
  const fs::path folder = dir / camera;
  std::vector<fs::path> videos;
  for (const std::string& ext : kVideoExtensions) {
    if (fs::is_regular_file(dir / (camera + ext))) videos.push_back(dir / (camera + ext));
  }
  const bool has_folder = fs::is_directory(folder);
  if (has_folder && !videos.empty()) {
    throw MismatchError(folder.string(), "camera " + camera + " has both a frame folder and " +
                                             videos[0].string() + "; keep one");
  }
  if (videos.size() > 1) {
    throw MismatchError(videos[0].string(),
                        "camera " + camera + " has more than one video; keep one");
  }
  CameraStream stream;
  stream.camera = camera;
  if (has_folder) {
    stream.path = folder;
    stream.frame_count = static_cast<int>(FrameIndices(folder).size());
    if (stream.frame_count == 0) {
      throw IoError(folder.string(),
                    "no frames for camera " + camera + ": expected 000000.png, 000001.png, ...");
    }
    return stream;
  }
  if (!videos.empty()) {
    stream.path = videos[0];
    stream.is_video = true;
    stream.frame_count = VideoFrameCount(stream.path);
    return stream;
  }
  throw IoError(folder.string(), "no stream for camera " + camera + ": expected the folder " +
                                     folder.string() + "/ of %06d.png frames or " +
                                     (dir / (camera + ".mp4")).string() + " / .avi");
}

cv::Mat ToGray(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat gray;
  cv::cvtColor(image, gray, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  return gray;
}

}  // namespace

std::vector<CameraStream> FindCameraStreams(const fs::path& dir,
                                            const std::vector<std::string>& cameras) {
  if (!fs::is_directory(dir)) throw IoError(dir.string(), "no such folder of camera streams");
  std::vector<CameraStream> streams;
  if (!cameras.empty()) {
    for (const std::string& camera : cameras) {
      if (camera.empty()) throw OptionsError("--cameras", "empty camera name");
      if (std::count(cameras.begin(), cameras.end(), camera) > 1) {
        throw OptionsError("--cameras", "camera " + camera + " is named twice");
      }
      streams.push_back(StreamOf(dir, camera));
    }
    return streams;
  }
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const fs::path& p = entry.path();
    if (entry.is_directory() && !FrameIndices(p).empty()) {
      names.push_back(p.filename().string());
    } else if (entry.is_regular_file() &&
               std::find(kVideoExtensions.begin(), kVideoExtensions.end(),
                         p.extension().string()) != kVideoExtensions.end()) {
      names.push_back(p.stem().string());
    }
  }
  std::sort(names.begin(), names.end());
  names.erase(std::unique(names.begin(), names.end()), names.end());
  if (names.empty()) {
    throw IoError(dir.string(),
                  "no camera streams: expected one sub-folder of %06d.png frames or one "
                  ".mp4/.avi video per camera");
  }
  for (const std::string& name : names) streams.push_back(StreamOf(dir, name));
  return streams;
}

CameraDetections DetectBoardInStream(const CameraStream& stream, const CalibrationBoard& board,
                                     const CornerDetectionOptions& options, int step,
                                     int max_frames,
                                     const std::function<void(int done)>& on_frame) {
  assert(step >= 1);
  options.Validate();
  CameraDetections detections;
  detections.name = stream.camera;
  detections.source = stream.path.string();
  auto take = [&](int frame, const cv::Mat& image, const std::string& what) {
    if (image.empty()) throw FormatError(what, "empty frame");
    if (detections.frames_read == 0) {
      detections.width = image.cols;
      detections.height = image.rows;
    } else if (image.cols != detections.width || image.rows != detections.height) {
      throw MismatchError(what, "frame is " + std::to_string(image.cols) + "x" +
                                    std::to_string(image.rows) + ", earlier frames are " +
                                    std::to_string(detections.width) + "x" +
                                    std::to_string(detections.height));
    }
    if (auto corners = DetectBoardCorners(ToGray(image), board, options)) {
      detections.corners_px[frame] = std::move(*corners);
    }
    ++detections.frames_read;
    if (on_frame) on_frame(detections.frames_read);
  };
  auto enough = [&] { return max_frames > 0 && detections.frames_read >= max_frames; };

  if (!stream.is_video) {
    for (int frame : FrameIndices(stream.path)) {
      if (frame % step != 0) continue;
      if (enough()) break;
      const fs::path file = stream.path / FrameFileName(frame, ".png");
      take(frame, ReadGrayImage(file), file.string());
    }
  } else {
    cv::VideoCapture capture(stream.path.string());
    if (!capture.isOpened()) throw IoError(stream.path.string(), "cannot open the video");
    cv::Mat image;
    for (int frame = 0; !enough(); ++frame) {
      if (frame % step != 0) {
        if (!capture.grab()) break;
        continue;
      }
      if (!capture.read(image)) break;
      take(frame, image, stream.path.string() + " frame " + std::to_string(frame));
    }
  }
  if (detections.frames_read == 0) {
    throw IoError(stream.path.string(), "no frames could be read for camera " + stream.camera);
  }
  return detections;
}

std::string CalibrationReportJson(const CalibrationResult& result,
                                  const CalibrationOptions& options,
                                  const std::vector<CameraStream>& streams,
                                  const fs::path& rig_path) {
  json report;
  report["format_version"] = 1;
  report["rig"] = rig_path.string();
  report["board"] = {{"inner_cols", options.board.inner_cols},
                     {"inner_rows", options.board.inner_rows},
                     {"square_m", options.board.square_m}};
  report["options"] = {{"distortion", DistortionModelName(options.distortion)},
                       {"robust_loss", RobustLossName(options.bundle_adjustment.loss)},
                       {"robust_loss_px", options.bundle_adjustment.loss_scale_px},
                       {"min_views_per_camera", options.min_views_per_camera},
                       {"max_intrinsics_views", options.max_intrinsics_views},
                       {"min_shared_frames", options.min_shared_frames},
                       {"frame_rate_hz", options.frame_rate_hz}};
  json cameras = json::array();
  for (size_t c = 0; c < result.cameras.size(); ++c) {
    const CameraCalibrationSummary& s = result.cameras[c];
    const Camera& cam = result.rig.cameras[c];
    const Eigen::Vector3d centre = cam.Center();
    cameras.push_back({{"name", s.name},
                       {"source", c < streams.size() ? streams[c].path.string() : ""},
                       {"frames_read", s.frames_read},
                       {"frames_with_board", s.frames_with_board},
                       {"intrinsics_rms_px", s.intrinsics_rms_px},
                       {"final_rms_px", s.final_rms_px},
                       {"K", {cam.fx, cam.fy, cam.cx, cam.cy}},
                       {"distortion", cam.distortion},
                       {"center_m", {centre.x(), centre.y(), centre.z()}}});
  }
  report["cameras"] = cameras;
  json baselines = json::array();
  for (const Baseline& b : result.baselines) {
    baselines.push_back({{"a", result.rig.cameras[b.camera_a].name},
                         {"b", result.rig.cameras[b.camera_b].name},
                         {"length_m", b.length_m}});
  }
  report["baselines"] = baselines;
  json links = json::array();
  for (const CameraLink& l : result.links) {
    links.push_back({{"parent", result.rig.cameras[l.parent].name},
                     {"child", result.rig.cameras[l.child].name},
                     {"shared_frames", l.shared_frames},
                     {"inlier_frames", l.inlier_frames},
                     {"rotation_spread_deg", l.rotation_spread_deg}});
  }
  report["links"] = links;
  const BundleAdjustmentSummary& ba = result.bundle_adjustment;
  report["bundle_adjustment"] = {
      {"initial_rms_px", ba.initial_rms_px}, {"final_rms_px", ba.final_rms_px},
      {"iterations", ba.iterations},         {"converged", ba.converged},
      {"termination", ba.termination},       {"board_poses", result.board_poses}};
  return report.dump(2) + "\n";
}

void WriteCalibrationReport(const fs::path& path, const CalibrationResult& result,
                            const CalibrationOptions& options,
                            const std::vector<CameraStream>& streams, const fs::path& rig_path) {
  WriteFileAtomically(path, CalibrationReportJson(result, options, streams, rig_path));
}

}  // namespace hair4d::calib
