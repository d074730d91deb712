#include "pipeline/output_folder.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "core/io/exr_map.h"
#include "core/io/image_io.h"
#include "core/mesh/oriented_points.h"
#include "core/orientation/orientation_preview.h"
#include "core/util/error.h"
#include "core/util/file_util.h"
#include "core/util/timer.h"

namespace hair4d {
namespace fs = std::filesystem;

namespace {

ExrHeader HeaderFor(const Camera& camera, int frame, const std::string& kind) {
  ExrHeader h;
  h.kind = kind;
  h.camera = camera.name;
  h.frame = frame;
  h.K = camera.K();
  h.cam_from_world.setIdentity();
  h.cam_from_world.topLeftCorner<3, 3>() = camera.R;
  h.cam_from_world.topRightCorner<3, 1>() = camera.t;
  return h;
}

// The file of `depth` (a map of depth.camera, made from every camera of `rig`): the label
// range in the header.
DepthMapFile DepthFileFor(const Rig& rig, const DepthMap& depth, int frame) {
  DepthMapFile file;
  file.header = HeaderFor(depth.camera, frame, "depth");
  file.header.units = "metres";
  file.header.depth_min_m = depth.labels.depth_min_m;
  file.header.depth_max_m = depth.labels.depth_max_m;
  for (const Camera& camera : rig.cameras) file.header.source_views.push_back(camera.name);
  file.depth_m = depth.depth_m;
  file.confidence = depth.confidence;
  if (!depth.hidden.empty()) depth.hidden.convertTo(file.hidden, CV_32F, 1.0 / 255.0);
  return file;
}

// Cameras with a support map: every camera but the first reference view.
std::vector<int> SupportCameras(const FramePipeline& pipeline) {
  std::vector<int> cameras;
  if (pipeline.support_rig() == nullptr) return cameras;
  for (size_t c = 0; c < pipeline.rig().cameras.size(); ++c) {
    if (static_cast<int>(c) != pipeline.references()[0]) cameras.push_back(static_cast<int>(c));
  }
  return cameras;
}

}  // namespace

OutputFolder::OutputFolder(fs::path out, Rig rig) : out_(std::move(out)), rig_(std::move(rig)) {}

fs::path OutputFolder::CameraFrame(const std::string& folder, int camera, int frame) const {
  return out_ / folder / rig_.cameras[camera].name / FrameFileName(frame, ".exr");
}

fs::path OutputFolder::DepthPath(int camera, int frame) const {
  return CameraFrame("depth", camera, frame);
}

fs::path OutputFolder::UncheckedPath(int camera, int frame) const {
  return CameraFrame("unchecked", camera, frame);
}

fs::path OutputFolder::SupportPath(int camera, int frame) const {
  return CameraFrame("support", camera, frame);
}

fs::path OutputFolder::OrientationPath(int camera, int frame, int level) const {
  const std::string suffix = level == 0 ? ".exr" : "_l" + std::to_string(level) + ".exr";
  return out_ / "orientation" / rig_.cameras[camera].name / (FrameFileName(frame, "") + suffix);
}

fs::path OutputFolder::OrientationPreviewPath(int camera, int frame) const {
  return out_ / "orientation" / rig_.cameras[camera].name / FrameFileName(frame, ".png");
}

fs::path OutputFolder::MeshPath(int frame) const {
  return out_ / "meshes" / FrameFileName(frame, ".vtp");
}

fs::path OutputFolder::DirectionPath(int camera, int frame) const {
  return CameraFrame("direction", camera, frame);
}

fs::path OutputFolder::PointsPath(int frame) const {
  return out_ / "points" / FrameFileName(frame, ".vtp");
}

fs::path OutputFolder::PointsPvdPath() const { return out_ / "points" / "points.pvd"; }

fs::path OutputFolder::StrandsPath(int frame) const {
  return out_ / "strands" / ("strands_" + FrameFileName(frame, ".vtp"));
}

fs::path OutputFolder::StrandsPvdPath() const { return out_ / "strands" / "strands.pvd"; }

fs::path OutputFolder::StrandsUsdPath() const { return out_ / "strands" / "strands.usd"; }

namespace {

// Frames (ascending) of the files `prefix`NNNNNN.vtp in `folder`.
std::vector<int> FramesOnDisk(const fs::path& folder, const std::string& prefix) {
  std::vector<int> frames;
  if (!fs::is_directory(folder)) return frames;
  const size_t digits = prefix.size();
  for (const auto& entry : fs::directory_iterator(folder)) {
    const std::string name = entry.path().filename().string();
    if (name.size() == digits + 10 && name.rfind(prefix, 0) == 0 &&
        name.substr(digits + 6) == ".vtp" &&
        name.find_first_not_of("0123456789", digits) == digits + 6) {
      frames.push_back(std::stoi(name.substr(digits, 6)));
    }
  }
  std::sort(frames.begin(), frames.end());
  return frames;
}

}  // namespace

std::vector<int> OutputFolder::PointFramesOnDisk() const {
  return FramesOnDisk(out_ / "points", "");
}

std::vector<int> OutputFolder::StrandFramesOnDisk() const {
  return FramesOnDisk(out_ / "strands", "strands_");
}

fs::path OutputFolder::SequenceFramePath(int frame) const {
  return out_ / "sequence" / ("hair_" + FrameFileName(frame, ".vtp"));
}

fs::path OutputFolder::PvdPath() const { return out_ / "sequence" / "hair.pvd"; }

fs::path OutputFolder::SequenceStatePath() const { return out_ / "sequence" / "tracker_state.bin"; }

fs::path OutputFolder::ReportPath(const std::string& name) const { return out_ / name; }

std::vector<int> OutputFolder::ReferencesOnDisk() const {
  std::vector<int> cameras;
  for (size_t i = 0; i < rig_.cameras.size(); ++i) {
    if (fs::is_directory(out_ / "depth" / rig_.cameras[i].name))
      cameras.push_back(static_cast<int>(i));
  }
  return cameras;
}

std::vector<fs::path> OutputFolder::FrameOutputs(const FramePipeline& pipeline, int frame) const {
  std::vector<fs::path> outputs;
  for (int r : pipeline.references()) outputs.push_back(DepthPath(r, frame));
  outputs.push_back(MeshPath(frame));
  if (pipeline.options().DepthOrdering()) {
    for (int r : pipeline.references()) outputs.push_back(UncheckedPath(r, frame));
  }
  for (int c : SupportCameras(pipeline)) outputs.push_back(SupportPath(c, frame));
  if (pipeline.options().save_orientation) {
    for (int r : pipeline.references()) outputs.push_back(OrientationPath(r, frame));
  }
  if (pipeline.options().directions) {
    for (int r : pipeline.references()) outputs.push_back(DirectionPath(r, frame));
    outputs.push_back(PointsPath(frame));
  }
  return outputs;
}

double OutputFolder::WriteFrame(const FramePipeline& pipeline, const FrameResult& result) const {
  Timer timer;
  const int frame = result.frame;
  const std::vector<int>& references = pipeline.references();
  const std::vector<int> support = SupportCameras(pipeline);
  for (size_t i = 0; i < support.size() && i < result.support.size(); ++i) {
    WriteDepthMap(SupportPath(support[i], frame), DepthFileFor(rig_, result.support[i], frame));
  }
  for (size_t i = 0; i < result.unchecked.size(); ++i) {
    WriteDepthMap(UncheckedPath(references[i], frame),
                  DepthFileFor(rig_, result.unchecked[i], frame));
  }
  for (size_t i = 0; i < references.size(); ++i) {
    const int r = references[i];
    WriteDepthMap(DepthPath(r, frame), DepthFileFor(rig_, result.depth[i], frame));
    if (i >= result.orientation.size()) continue;
    for (size_t l = 0; l < result.orientation[i].size(); ++l) {
      const OrientationField& f = result.orientation[i][l];
      OrientationFile file;
      file.header = HeaderFor(rig_.cameras[r], frame, "orientation");
      file.header.units = "level " + std::to_string(l);
      file.re = f.re;
      file.im = f.im;
      file.confidence = f.confidence;
      WriteOrientationField(OrientationPath(r, frame, static_cast<int>(l)), file);
      if (l == 0) WriteImage(OrientationPreviewPath(r, frame), OrientationPreview(f));
    }
  }
  for (size_t i = 0; i < references.size() && i < result.directions.size(); ++i) {
    WriteDirection(references[i], frame, result.directions[i].direction);
  }
  if (pipeline.options().directions) {
    WritePoints(frame, result.points);
    // Every frame whose points are on disk, so that a resumed run lists the earlier ones.
    WritePointsPvd(PointFramesOnDisk());
  }
  WritePolyData(MeshPath(frame), result.mesh);
  return timer.ElapsedSeconds();
}

FrameState OutputFolder::ReadState(
    const FramePipeline& pipeline, int frame,
    const std::function<std::vector<cv::Mat>(int)>& read_images) const {
  FrameState state;
  const bool ordering = pipeline.options().DepthOrdering();
  bool any = false;
  for (int r : pipeline.references()) {
    any = any || fs::exists(ordering ? UncheckedPath(r, frame) : DepthPath(r, frame));
  }
  if (!any) return state;
  state.frame = frame;
  state.images = read_images(frame);
  for (int r : pipeline.references()) {
    const fs::path path = ordering ? UncheckedPath(r, frame) : DepthPath(r, frame);
    state.prediction_depth_m.push_back(fs::exists(path) ? ReadDepthMap(path).depth_m : cv::Mat());
  }
  state.support_depth_m.resize(rig_.cameras.size());
  for (int c : SupportCameras(pipeline)) {
    const fs::path path = SupportPath(c, frame);
    if (fs::exists(path)) {
      state.support_depth_m[c] =
          ReadDepthMapForCamera(path, pipeline.support_rig()->cameras[c]).depth_m;
    }
  }
  return state;
}

std::vector<DepthMap> OutputFolder::ReadDepthMaps(const std::vector<int>& cameras,
                                                  int frame) const {
  std::vector<DepthMap> maps;
  for (int c : cameras) maps.push_back(ReadDepthMapForCamera(DepthPath(c, frame), rig_.cameras[c]));
  return maps;
}

PolyData OutputFolder::ReadMesh(int frame) const { return ReadPolyData(MeshPath(frame)); }

void OutputFolder::WriteDirection(int camera, int frame, const cv::Mat& direction) const {
  DirectionMapFile file;
  file.header = HeaderFor(rig_.cameras[camera], frame, "direction");
  file.header.units = "unit vector, world frame";
  for (const Camera& c : rig_.cameras) file.header.source_views.push_back(c.name);
  file.direction = direction;
  WriteDirectionMap(DirectionPath(camera, frame), file);
}

cv::Mat OutputFolder::ReadDirection(int camera, int frame) const {
  const fs::path path = DirectionPath(camera, frame);
  const DirectionMapFile file = ReadDirectionMap(path);
  const Camera& c = rig_.cameras[camera];
  if (file.direction.cols != c.width || file.direction.rows != c.height) {
    throw MismatchError(path.string(),
                        "direction map is " + std::to_string(file.direction.cols) + "x" +
                            std::to_string(file.direction.rows) + ", camera '" + c.name + "' is " +
                            std::to_string(c.width) + "x" + std::to_string(c.height));
  }
  return file.direction;
}

void OutputFolder::WritePoints(int frame, const OrientedPoints& points) const {
  WritePolyData(PointsPath(frame),
                OrientedPointsToPolyData(points, frame, frame / rig_.frame_rate_hz));
}

OrientedPoints OutputFolder::ReadPoints(int frame) const {
  const fs::path path = PointsPath(frame);
  return OrientedPointsFromPolyData(ReadPolyData(path), path.string());
}

void OutputFolder::WritePointsPvd(const std::vector<int>& frames) const {
  std::vector<PvdEntry> entries;
  for (int f : frames)
    entries.push_back({f / rig_.frame_rate_hz, PointsPath(f).filename().string()});
  hair4d::WritePvd(PointsPvdPath(), entries);
}

void OutputFolder::WriteStrands(const StrandSet& set) const {
  const fs::path path = StrandsPath(set.frame);
  ValidateStrandSet(set, path.string());
  WritePolyData(path, StrandSetToPolyData(set));
}

StrandSet OutputFolder::ReadStrands(int frame) const {
  const fs::path path = StrandsPath(frame);
  StrandSet set = StrandSetFromPolyData(ReadPolyData(path), path.string());
  if (set.frame != frame) {
    throw FormatError(path.string(), "holds frame " + std::to_string(set.frame));
  }
  return set;
}

void OutputFolder::WriteStrandsPvd(const std::vector<int>& frames) const {
  std::vector<PvdEntry> entries;
  for (int f : frames)
    entries.push_back({f / rig_.frame_rate_hz, StrandsPath(f).filename().string()});
  hair4d::WritePvd(StrandsPvdPath(), entries);
}

void OutputFolder::WriteSequenceFrame(int frame, const PolyData& mesh) const {
  WritePolyData(SequenceFramePath(frame), mesh);
}

void OutputFolder::WritePvd(const std::vector<int>& frames) const {
  std::vector<PvdEntry> entries;
  for (int f : frames)
    entries.push_back({f / rig_.frame_rate_hz, SequenceFramePath(f).filename().string()});
  hair4d::WritePvd(PvdPath(), entries);
}

std::optional<std::string> OutputFolder::ReadSequenceState() const {
  if (!fs::exists(SequenceStatePath())) return std::nullopt;
  return ReadFile(SequenceStatePath());
}

void OutputFolder::WriteSequenceState(const std::string& bytes) const {
  WriteFileAtomically(SequenceStatePath(), bytes);
}

fs::path CaptureOfOutput(const fs::path& out, const std::string& missing_hint) {
  const fs::path run_path = out / "run.json";
  if (!fs::exists(run_path)) throw IoError(run_path.string(), missing_hint);
  nlohmann::json run;
  try {
    run = nlohmann::json::parse(ReadFile(run_path));
  } catch (const nlohmann::json::parse_error&) {
    throw FormatError(run_path.string(), "malformed JSON");
  }
  const nlohmann::json options = run.value("options", nlohmann::json::object());
  const std::string capture = options.is_object() ? options.value("capture", "") : "";
  if (capture.empty()) throw FormatError(run_path.string(), "names no capture folder");
  return capture;
}

DepthMap ReadDepthMapForCamera(const fs::path& path, const Camera& camera) {
  const DepthMapFile file = ReadDepthMap(path);
  if (file.depth_m.cols != camera.width || file.depth_m.rows != camera.height) {
    throw MismatchError(path.string(), "depth map is " + std::to_string(file.depth_m.cols) + "x" +
                                           std::to_string(file.depth_m.rows) + ", camera '" +
                                           camera.name + "' is " + std::to_string(camera.width) +
                                           "x" + std::to_string(camera.height));
  }
  DepthMap depth;
  depth.camera = camera;
  depth.depth_m = file.depth_m;
  depth.confidence = file.confidence;
  if (!file.hidden.empty()) depth.hidden = file.hidden > 0.5f;
  if (std::isfinite(file.header.depth_min_m) && std::isfinite(file.header.depth_max_m)) {
    depth.labels.depth_min_m = file.header.depth_min_m;
    depth.labels.depth_max_m = file.header.depth_max_m;
  }
  return depth;
}

}  // namespace hair4d
