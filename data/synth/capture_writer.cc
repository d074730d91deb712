#include "data/synth/capture_writer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>

#include "core/io/exr_map.h"
#include "core/io/image_io.h"
#include "core/io/rig_json.h"
#include "core/util/error.h"
#include "core/util/file_util.h"
#include "core/util/parallel_for.h"
#include "core/util/timer.h"
#include "data/synth/random.h"

namespace hair4d::synth {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr int kSceneFormatVersion = 1;
constexpr uint32_t kPlateSeedSalt = 0x5a17e5u;  // plates get noise of their own

template <typename T>
std::string Str(const T& v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string VideoExtension(VideoFormat f) { return f == VideoFormat::kMp4 ? ".mp4" : ".avi"; }

json Vec(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

json Matrix(const Eigen::Matrix3d& m) {
  json a = json::array();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) a.push_back(m(r, c));
  return a;
}

json Rows(const Eigen::Matrix3d& m) {
  json a = json::array();
  for (int r = 0; r < 3; ++r) a.push_back(json::array({m(r, 0), m(r, 1), m(r, 2)}));
  return a;
}

ExrHeader HeaderFor(const Camera& cam, const std::string& kind, int frame) {
  ExrHeader h;
  h.kind = kind;
  h.camera = cam.name;
  h.frame = frame;
  h.units = "metres";
  h.K = cam.K();
  h.cam_from_world.setIdentity();
  h.cam_from_world.topLeftCorner<3, 3>() = cam.R;
  h.cam_from_world.topRightCorner<3, 1>() = cam.t;
  h.source_views = {cam.name};
  return h;
}

// Paths of one frame's outputs.
struct FramePaths {
  std::vector<fs::path> color, mask, depth, orientation;  // per camera (colour empty with video)
  fs::path strands, board;
  std::vector<fs::path> All() const {
    std::vector<fs::path> all;
    for (const auto* v : {&color, &mask, &depth, &orientation})
      all.insert(all.end(), v->begin(), v->end());
    if (!strands.empty()) all.push_back(strands);
    if (!board.empty()) all.push_back(board);
    return all;
  }
};

// Where the hair masks of the capture go.
fs::path MaskFolder(const SynthCaptureOptions& o) {
  return o.masks_in_groundtruth ? o.out_dir / "groundtruth" / "masks" : o.out_dir / "masks";
}

FramePaths PathsOf(const SynthCaptureOptions& o, const Rig& rig, int frame) {
  FramePaths p;
  const fs::path& out = o.out_dir;
  const std::string png = FrameFileName(frame, ".png");
  const std::string exr = FrameFileName(frame, ".exr");
  for (const Camera& cam : rig.cameras) {
    if (o.video == VideoFormat::kNone) p.color.push_back(out / cam.name / png);
    if (o.rig == RigPreset::kCheckerboard) continue;
    p.mask.push_back(MaskFolder(o) / cam.name / png);
    p.depth.push_back(out / "groundtruth" / "depth" / cam.name / exr);
    p.orientation.push_back(out / "groundtruth" / "orientation" / cam.name / exr);
  }
  if (o.rig == RigPreset::kCheckerboard) {
    p.board = out / "groundtruth" / "board" / FrameFileName(frame, ".json");
  } else {
    p.strands = out / "groundtruth" / "strands" / FrameFileName(frame, ".vtp");
  }
  return p;
}

bool AllExist(const std::vector<fs::path>& paths) {
  std::error_code ec;
  for (const fs::path& p : paths)
    if (!fs::is_regular_file(p, ec)) return false;
  return true;
}

bool Exists(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

// Simulation steps of the subframes of `frame` (motion blur spreads them over
// the open shutter, centred on the frame time).
std::vector<int64_t> SubframeSteps(const SynthCaptureOptions& o, int substeps, int frame) {
  const int64_t centre = static_cast<int64_t>(frame) * substeps;
  if (!o.motion_blur) return {centre};
  std::vector<int64_t> steps;
  const int n = o.motion_blur_subframes;
  for (int k = 0; k < n; ++k) {
    const double f = static_cast<double>(k) / (n - 1) - 0.5;
    steps.push_back(centre + std::llround(f * o.shutter_fraction * substeps));
  }
  return steps;
}

void CheckOutputFolder(const SynthCaptureOptions& o, const std::string& scene_text) {
  const fs::path scene_path = o.out_dir / "groundtruth" / "scene.json";
  std::error_code ec;
  if (!fs::exists(o.out_dir, ec)) return;
  if (!fs::is_directory(o.out_dir, ec)) throw IoError(o.out_dir.string(), "is not a folder");
  if (fs::is_empty(o.out_dir, ec)) return;
  if (!Exists(scene_path))
    throw MismatchError(o.out_dir.string(),
                        "is not empty and holds no synthetic capture (no groundtruth/scene.json); "
                        "refusing to write into it");
  if (ReadFile(scene_path) != scene_text)
    throw MismatchError(scene_path.string(),
                        "describes a different synthetic capture (other preset, seed, size or "
                        "options); use another --out folder or remove this one");
}

void WriteJsonFile(const fs::path& path, const json& j) {
  EnsureWritableDirectory(path.parent_path());
  WriteFileAtomically(path, j.dump(2) + "\n");
}

json BoardJson(const Rig& rig, const Checkerboard& board, const Eigen::Isometry3d& pose, int frame,
               double time_s) {
  json j;
  j["format_version"] = kSceneFormatVersion;
  j["frame"] = frame;
  j["time_s"] = time_s;
  j["inner_corners"] = json::array({board.inner_cols, board.inner_rows});
  j["square_size_m"] = board.square_m;
  j["corner_order"] =
      "index = row * inner_cols + col; corner (col,row) at (col,row,0)*square in board frame";
  j["world_from_board"] = {{"R", Matrix(pose.linear())}, {"t", Vec(pose.translation())}};
  const std::vector<Eigen::Vector3d> corners = board.CornersInBoard();
  json world = json::array();
  for (const Eigen::Vector3d& c : corners) world.push_back(Vec(pose * c));
  j["corners_world"] = world;
  json cams = json::array();
  // The printed side faces board -z.
  const Eigen::Vector3d normal = pose.linear() * Eigen::Vector3d(0, 0, -1);
  for (const Camera& cam : rig.cameras) {
    json px = json::array(), vis = json::array();
    for (const Eigen::Vector3d& c : corners) {
      const Eigen::Vector3d w = pose * c;
      const std::optional<Eigen::Vector2d> p = cam.Project(w);
      const bool facing = normal.dot(cam.Center() - w) > 0;
      if (p) {
        px.push_back(json::array({p->x(), p->y()}));
      } else {
        px.push_back(json::array({nullptr, nullptr}));
      }
      vis.push_back(p.has_value() && facing && cam.InImage(*p));
    }
    cams.push_back({{"name", cam.name}, {"corners_px", px}, {"visible", vis}});
  }
  j["cameras"] = cams;
  return j;
}

// Writes groundtruth/head/<frame>.json unless it exists (it is deterministic).
void WriteHeadTruth(const SynthCaptureOptions& o, const StrandSimulator& simulator, int frame) {
  const fs::path path = HeadTruthPath(o.out_dir, frame);
  if (Exists(path)) return;
  const double time_s = HeadTruthTime_s(simulator, frame);
  WriteFileAtomically(path, HeadTruthJson(HeadStateAt(o.motion, time_s), frame, time_s));
}

// Runs fn(c) for every camera on up to `threads` threads (0: one per core); rethrows
// the first error.
template <typename Fn>
void ForEachCamera(int cams, int threads, const Fn& fn) {
  ParallelForEach(0, cams, threads > 0 ? threads : HardwareThreads(), Split::kInterleaved, fn);
}

class VideoSet {
 public:
  VideoSet(const SynthCaptureOptions& o, const Rig& rig) {
    if (o.video == VideoFormat::kNone) return;
    for (const Camera& cam : rig.cameras) {
      const fs::path final_path = o.out_dir / (cam.name + VideoExtension(o.video));
      final_.push_back(final_path);
      if (Exists(final_path)) continue;
      needed_ = true;
    }
    if (!needed_) return;
    const int fourcc = o.video == VideoFormat::kMp4 ? cv::VideoWriter::fourcc('m', 'p', '4', 'v')
                                                    : cv::VideoWriter::fourcc('M', 'J', 'P', 'G');
    for (size_t c = 0; c < final_.size(); ++c) {
      tmp_.push_back(TemporarySibling(final_[c]));
      writers_.emplace_back();
      if (!writers_.back().open(tmp_.back().string(), fourcc, rig.frame_rate_hz,
                                cv::Size(o.width, o.height), true))
        throw IoError(final_[c].string(), "cannot open a video writer (codec unavailable?)");
    }
  }
  ~VideoSet() {
    for (cv::VideoWriter& w : writers_) w.release();
    std::error_code ec;
    for (const fs::path& t : tmp_) fs::remove(t, ec);
  }
  // True when every frame must be rendered for the videos.
  bool needed() const { return needed_; }
  void Write(int camera, const cv::Mat& image) {
    if (needed_) writers_[camera].write(image);
  }
  void Finish() {
    if (!needed_) return;
    for (size_t c = 0; c < writers_.size(); ++c) {
      writers_[c].release();
      std::error_code ec;
      if (!Exists(tmp_[c]) || fs::file_size(tmp_[c], ec) == 0)
        throw IoError(final_[c].string(), "the video writer produced no file");
      fs::rename(tmp_[c], final_[c], ec);
      if (ec)
        throw IoError(final_[c].string(), "cannot rename the finished video: " + ec.message());
    }
    tmp_.clear();
    needed_ = false;
  }

 private:
  bool needed_ = false;
  std::vector<fs::path> final_, tmp_;
  std::vector<cv::VideoWriter> writers_;
};

}  // namespace

void SynthCaptureOptions::Validate() const {
  auto fail = [](const std::string& field, const std::string& value, const std::string& rule) {
    throw OptionsError(field, value + " " + rule);
  };
  if (out_dir.empty()) fail("out_dir", "(empty)", "is required");
  if (frames < 1 || frames > 100000) fail("frames", Str(frames), "is outside [1, 100000]");
  if (width < 16 || width > 8192) fail("width", Str(width), "is outside [16, 8192] pixels");
  if (height < 16 || height > 8192) fail("height", Str(height), "is outside [16, 8192] pixels");
  if (motion_blur_subframes < 3 || motion_blur_subframes > 15 || motion_blur_subframes % 2 == 0)
    fail("motion_blur_subframes", Str(motion_blur_subframes), "is not odd in [3, 15]");
  if (!(shutter_fraction > 0 && shutter_fraction <= 1))
    fail("shutter_fraction", Str(shutter_fraction), "is outside (0, 1]");
  hair.Validate();
  motion.Validate();
  dynamics.Validate();
  render.Validate();
}

void ApplyHairPreset(const std::string& preset, SynthCaptureOptions* o) {
  if (preset == "demo" || preset == "wavy") {
    o->hair.preset = HairPreset::kWavy;
  } else if (preset == "straight") {
    o->hair.preset = HairPreset::kStraight;
  } else if (preset == "curly") {
    o->hair.preset = HairPreset::kCurly;
  } else {
    throw OptionsError("--preset", "'" + preset + "' is not one of demo, straight, wavy, curly");
  }
  o->preset_name = preset;
  o->hair.strand_count = 10000;
}

SynthCaptureOptions SynthPresetOptions(const std::string& preset) {
  SynthCaptureOptions o;
  ApplyHairPreset(preset, &o);
  return o;
}

std::string SceneJson(const SynthCaptureOptions& o) {
  json j;
  j["format_version"] = kSceneFormatVersion;
  j["generator"] = "hair4d synth";
  j["preset"] = o.preset_name;
  j["rig"] = RigPresetName(o.rig);
  j["frames"] = o.frames;
  j["frame_rate_hz"] = kSynthFrameRate_hz;
  j["image_size"] = json::array({o.width, o.height});
  j["seed"] = o.hair.seed;
  j["world_frame"] = "metres, y up, face toward +z, head centre at the origin at rest";
  if (o.rig == RigPreset::kCheckerboard) {
    const Checkerboard board;
    j["checkerboard"] = {{"inner_corners", json::array({board.inner_cols, board.inner_rows})},
                         {"square_size_m", board.square_m}};
  } else {
    j["hair"] = {{"style", HairPresetName(o.hair.preset)},
                 {"strand_count", o.hair.strand_count},
                 {"points_per_strand", o.hair.PointsPerStrand()},
                 {"length_range_m", json::array({o.hair.MinLength(), o.hair.MaxLength()})},
                 {"strands_per_clump", o.hair.strands_per_clump},
                 {"clump_strength", o.hair.clump_strength},
                 {"layer_thickness_m", o.hair.layer_thickness_m}};
    j["head_ellipsoid"] = {{"centre_m", json::array({0.0, 0.0, 0.0})},
                           {"semi_axes_m", Vec(Ellipsoid().semi_axes_m)}};
    j["head_motion"] = {{"model",
                         "R = Ry(yaw) Rx(nod) about pivot; yaw = A sin(2 pi f t), "
                         "nod = A sin(2 pi f t + phase)"},
                        {"yaw_amplitude_rad", o.motion.yaw_amplitude_rad},
                        {"yaw_frequency_hz", o.motion.yaw_frequency_hz},
                        {"nod_amplitude_rad", o.motion.nod_amplitude_rad},
                        {"nod_frequency_hz", o.motion.nod_frequency_hz},
                        {"nod_phase_rad", o.motion.nod_phase_rad},
                        {"pivot_m", Vec(o.motion.pivot_m)}};
    j["strand_dynamics"] = {{"root_frequency_hz", o.dynamics.root_frequency_hz},
                            {"tip_frequency_hz", o.dynamics.tip_frequency_hz},
                            {"damping_ratio", o.dynamics.damping_ratio},
                            {"lag_gain", o.dynamics.lag_gain},
                            {"substeps_per_frame", o.dynamics.substeps_per_frame},
                            {"preroll_s", o.dynamics.preroll_s},
                            {"clearance_m", o.dynamics.clearance_m}};
    j["mask_rule"] =
        "255 where the pixel-centre subsample sees a strand or at least 1/3 of the "
        "pixel's subsamples do";
  }
  j["render"] = {{"supersampling", o.render.supersampling},
                 {"strand_width_px", o.render.strand_width_px},
                 {"noise_sigma", o.render.noise_sigma},
                 {"motion_blur", o.motion_blur},
                 {"motion_blur_subframes", o.motion_blur ? o.motion_blur_subframes : 1},
                 {"shutter_fraction", o.motion_blur ? o.shutter_fraction : 0.0}};
  j["video"] = o.video == VideoFormat::kNone ? "none" : VideoExtension(o.video).substr(1);
  // Keys only when set, so captures made before these options still resume.
  if (o.background_plates && o.rig != RigPreset::kCheckerboard)
    j["background_plates"] = "plates/<cam>.png";
  if (o.masks_in_groundtruth && o.rig != RigPreset::kCheckerboard) j["masks"] = "groundtruth/masks";
  if (o.render.noise_grain_px > 0) j["render"]["noise_grain_px"] = o.render.noise_grain_px;
  return j.dump(2) + "\n";
}

fs::path HeadTruthPath(const fs::path& capture, int frame) {
  return capture / "groundtruth" / "head" / FrameFileName(frame, ".json");
}

double HeadTruthTime_s(const StrandSimulator& simulator, int frame) {
  // As StrandSimulator::Assemble computes the time of the frame's step.
  return static_cast<double>(static_cast<int64_t>(frame) * simulator.substeps_per_frame()) *
         simulator.step_s();
}

std::string HeadTruthJson(const HeadState& head, int frame, double time_s) {
  json j;
  j["frame"] = frame;
  j["time_s"] = time_s;
  j["pose"] = "world_from_head: X_world = R X_head + t_m; head frame origin at the head centre";
  j["R"] = Rows(head.world_from_head.linear());
  j["t_m"] = Vec(head.world_from_head.translation());
  j["angular_velocity_rad_s"] = Vec(head.angular_velocity);
  return j.dump(2) + "\n";
}

PolyData StrandsPolyData(const HairModel& model, const HairFrame& frame, int frame_index) {
  PolyData data;
  data.points = frame.points;
  PointArray ids{"strand_id", 1, PointArray::Type::kInt32, {}};
  PointArray index{"point_index", 1, PointArray::Type::kInt32, {}};
  ids.values.reserve(frame.points.size());
  index.values.reserve(frame.points.size());
  data.lines.resize(model.StrandCount());
  for (int i = 0; i < model.StrandCount(); ++i) {
    for (int k = model.offsets[i]; k < model.offsets[i + 1]; ++k) {
      data.lines[i].push_back(k);
      ids.values.push_back(i);
      index.values.push_back(k - model.offsets[i]);
    }
  }
  data.point_arrays.push_back(std::move(ids));
  data.point_arrays.push_back(std::move(index));
  data.field_values = {{"frame", static_cast<double>(frame_index)}, {"time_s", frame.time_s}};
  return data;
}

SynthCaptureSummary WriteSynthCapture(const SynthCaptureOptions& o, const SynthProgress& progress) {
  o.Validate();
  const Timer timer;
  const std::string scene_text = SceneJson(o);
  CheckOutputFolder(o, scene_text);
  EnsureWritableDirectory(o.out_dir);
  RemoveTemporaryLeftovers(o.out_dir);
  const fs::path scene_path = o.out_dir / "groundtruth" / "scene.json";
  if (!Exists(scene_path)) {
    EnsureWritableDirectory(scene_path.parent_path());
    WriteFileAtomically(scene_path, scene_text);
  }
  const Rig rig = MakeRig(o.rig, o.width, o.height);
  if (!Exists(o.out_dir / "rig.json")) WriteRigJson(rig, o.out_dir / "rig.json");
  // Folders.
  for (const Camera& cam : rig.cameras) {
    if (o.video == VideoFormat::kNone) EnsureWritableDirectory(o.out_dir / cam.name);
    if (o.rig == RigPreset::kCheckerboard) continue;
    EnsureWritableDirectory(MaskFolder(o) / cam.name);
    EnsureWritableDirectory(o.out_dir / "groundtruth" / "depth" / cam.name);
    EnsureWritableDirectory(o.out_dir / "groundtruth" / "orientation" / cam.name);
  }
  EnsureWritableDirectory(o.out_dir / "groundtruth" /
                          (o.rig == RigPreset::kCheckerboard ? "board" : "strands"));

  SynthCaptureSummary summary;
  summary.frames_total = o.frames;
  VideoSet videos(o, rig);
  const int cams = static_cast<int>(rig.cameras.size());
  const uint32_t seed = o.hair.seed;

  if (o.rig == RigPreset::kCheckerboard) {
    const Checkerboard board;
    const int substeps = o.dynamics.substeps_per_frame;
    const double step_s = 1.0 / (rig.frame_rate_hz * substeps);
    for (int f = 0; f < o.frames; ++f) {
      const FramePaths paths = PathsOf(o, rig, f);
      if (AllExist(paths.All()) && !videos.needed()) {
        ++summary.frames_skipped;
      } else {
        std::vector<Eigen::Isometry3d> poses;
        for (int64_t s : SubframeSteps(o, substeps, f))
          poses.push_back(BoardPoseAt(board, s * step_s));
        std::vector<cv::Mat> images(cams);
        ForEachCamera(cams, o.render.threads, [&](int c) {
          images[c] =
              RenderBoardView(rig.cameras[c], board, poses, o.render,
                              MixSeed(seed, static_cast<uint32_t>(c), static_cast<uint32_t>(f)));
        });
        for (int c = 0; c < cams; ++c) {
          if (o.video == VideoFormat::kNone) {
            if (!Exists(paths.color[c])) WriteImage(paths.color[c], images[c]);
          } else {
            videos.Write(c, images[c]);
          }
        }
        if (!Exists(paths.board))
          WriteJsonFile(paths.board,
                        BoardJson(rig, board, BoardPoseAt(board, f / rig.frame_rate_hz), f,
                                  f / rig.frame_rate_hz));
        ++summary.frames_rendered;
      }
      if (progress) progress(f + 1, o.frames);
    }
    videos.Finish();
    summary.seconds = timer.ElapsedSeconds();
    return summary;
  }

  if (o.background_plates) {
    EnsureWritableDirectory(o.out_dir / "plates");
    ForEachCamera(cams, o.render.threads, [&](int c) {
      const fs::path plate = o.out_dir / "plates" / (rig.cameras[c].name + ".png");
      if (!Exists(plate))
        WriteImage(plate,
                   RenderBackgroundPlate(rig.cameras[c], o.render,
                                         MixSeed(seed ^ kPlateSeedSalt, static_cast<uint32_t>(c))));
    });
  }
  const HairModel model = GenerateHair(o.hair);
  StrandSimulator simulator(model, o.motion, o.dynamics, rig.frame_rate_hz);
  EnsureWritableDirectory(o.out_dir / "groundtruth" / "head");
  for (int f = 0; f < o.frames; ++f) {
    const FramePaths paths = PathsOf(o, rig, f);
    // Not one of the frame's outputs: a capture made before the head truth gains it on a
    // resume without rendering.
    WriteHeadTruth(o, simulator, f);
    if (AllExist(paths.All()) && !videos.needed()) {
      ++summary.frames_skipped;
      if (progress) progress(f + 1, o.frames);
      continue;
    }
    const std::vector<int64_t> steps = SubframeSteps(o, simulator.substeps_per_frame(), f);
    std::vector<PreparedFrame> prepared;
    prepared.reserve(steps.size());
    for (int64_t s : steps)
      prepared.push_back(PrepareFrame(model, simulator.FrameAtStep(s), o.render));
    std::vector<const PreparedFrame*> subframes;
    for (const PreparedFrame& p : prepared) subframes.push_back(&p);
    const PreparedFrame& truth = prepared[prepared.size() / 2];
    const std::vector<RenderedView> views =
        RenderHairViews(rig, model, subframes, o.render, seed, f);
    for (int c = 0; c < cams; ++c) {
      const Camera& cam = rig.cameras[c];
      const RenderedView& v = views[c];
      if (o.video == VideoFormat::kNone) {
        if (!Exists(paths.color[c])) WriteImage(paths.color[c], v.color);
      } else {
        videos.Write(c, v.color);
      }
      if (!Exists(paths.mask[c])) WriteImage(paths.mask[c], v.mask);
      if (!Exists(paths.depth[c])) {
        ExrImage depth;
        depth.header = HeaderFor(cam, "groundtruth_depth", f);
        // Depth range of the valid (finite) pixels; NaN when the view is empty.
        float lo = std::numeric_limits<float>::infinity(), hi = -lo;
        for (int y = 0; y < v.depth_m.rows; ++y) {
          const float* row = v.depth_m.ptr<float>(y);
          for (int x = 0; x < v.depth_m.cols; ++x) {
            if (!std::isfinite(row[x])) continue;
            lo = std::min(lo, row[x]);
            hi = std::max(hi, row[x]);
          }
        }
        if (lo <= hi) {
          depth.header.depth_min_m = lo;
          depth.header.depth_max_m = hi;
        }
        depth.channels = {{"Z", v.depth_m}, {"strand_id", v.strand_id}, {"hair", v.hair}};
        WriteExr(paths.depth[c], depth);
      }
      if (!Exists(paths.orientation[c])) {
        ExrImage orient;
        orient.header = HeaderFor(cam, "groundtruth_orientation", f);
        orient.header.units = "";
        orient.channels = {{"orientation.re", v.orientation_re},
                           {"orientation.im", v.orientation_im},
                           {"confidence", v.confidence}};
        WriteExr(paths.orientation[c], orient);
      }
    }
    if (!Exists(paths.strands))
      WritePolyData(paths.strands, StrandsPolyData(model, truth.frame, f));
    ++summary.frames_rendered;
    if (progress) progress(f + 1, o.frames);
  }
  videos.Finish();
  summary.seconds = timer.ElapsedSeconds();
  return summary;
}

}  // namespace hair4d::synth
