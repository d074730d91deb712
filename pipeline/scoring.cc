#include "pipeline/scoring.h"

#include <cmath>
#include <map>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <set>
#include <sstream>

#include "core/eval/depth_eval.h"
#include "core/eval/error_image.h"
#include "core/eval/head_pose_eval.h"
#include "core/eval/strand_eval.h"
#include "core/eval/strand_image.h"
#include "core/geometry/nearest_neighbors.h"
#include "core/io/capture_reader.h"
#include "core/io/exr_map.h"
#include "core/io/image_io.h"
#include "core/io/rig_json.h"
#include "core/io/vtk_polydata.h"
#include "core/stereo/line_fusion.h"
#include "core/util/error.h"
#include "core/util/file_util.h"
#include "pipeline/frame_range.h"
#include "pipeline/head_pose_file.h"
#include "pipeline/output_folder.h"
#include "temporal/temporal_metrics.h"

namespace hair4d {
namespace fs = std::filesystem;
using nlohmann::json;
using ProgressFn = std::function<void(const std::string&, int, int)>;

namespace {

constexpr double kDepthErrorFullScale_mm = 10.0;       // red in the depth error images
constexpr double kDirectionErrorFullScale_deg = 90.0;  // red in the direction error images

json Num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

// A hair mask from a ground-truth channel stored as 0/1 float or integer.
cv::Mat HairMask(const cv::Mat& channel) {
  cv::Mat as_float, mask;
  channel.convertTo(as_float, CV_32F);
  cv::compare(as_float, 0.5, mask, cv::CMP_GT);
  return mask;
}

json ScoresJson(const DepthScores& s) {
  return {{"valid_pixels", s.valid_pixels},
          {"accuracy_median_mm", Num(s.accuracy_median_mm)},
          {"accuracy_p90_mm", Num(s.accuracy_p90_mm)},
          {"accuracy_within_2mm", Num(s.accuracy_within_2mm)},
          {"precision_2mm", Num(s.precision_2mm)},
          {"truth_pixels", s.truth_pixels},
          {"completeness_2mm", Num(s.completeness_2mm)},
          {"completeness_5mm", Num(s.completeness_5mm)},
          {"f_score_2mm", Num(s.f_score_2mm)},
          {"depth_error_median_mm", Num(s.depth_error_median_mm)},
          {"depth_error_p90_mm", Num(s.depth_error_p90_mm)}};
}

json OrientationJson(const OrientationScores& o) {
  return {{"pixels", o.pixels},
          {"median_error_deg", Num(o.median_error_deg)},
          {"median_error_confident_deg", Num(o.median_error_confident_deg)}};
}

json DirectionJson(const DirectionScores& d) {
  return {{"points", d.points},
          {"median_error_deg", Num(d.median_error_deg)},
          {"p90_error_deg", Num(d.p90_error_deg)}};
}

json CloudJson(const CloudScores& s) {
  return {{"points", s.points},
          {"accuracy_median_mm", Num(s.accuracy_median_mm)},
          {"accuracy_p90_mm", Num(s.accuracy_p90_mm)},
          {"precision_2mm", Num(s.precision_2mm)},
          {"truth_points", s.truth_points},
          {"completeness_2mm", Num(s.completeness_2mm)},
          {"completeness_5mm", Num(s.completeness_5mm)},
          {"f_score_2mm", Num(s.f_score_2mm)},
          {"direction_points", s.direction.points},
          {"direction_error_median_deg", Num(s.direction.median_error_deg)},
          {"direction_error_p90_deg", Num(s.direction.p90_error_deg)}};
}

// OUT/direction/<cam>/<frame>.exr (CV_32FC3), checked against its depth map's size.
cv::Mat ReadDirectionFor(const fs::path& path, const cv::Size& depth_size) {
  const cv::Mat direction = ReadDirectionMap(path).direction;
  if (direction.size() != depth_size) {
    throw MismatchError(path.string(), "direction map is " + std::to_string(direction.cols) + "x" +
                                           std::to_string(direction.rows) + ", its depth map " +
                                           std::to_string(depth_size.width) + "x" +
                                           std::to_string(depth_size.height));
  }
  return direction;
}

std::vector<double> FiniteValues(const cv::Mat& map) {
  std::vector<double> values;
  for (auto it = map.begin<float>(); it != map.end<float>(); ++it) {
    if (std::isfinite(*it)) values.push_back(*it);
  }
  return values;
}

// Running mean of each figure over frames (frames with no valid value are skipped).
struct MeanOf {
  std::map<std::string, std::pair<double, int>> sums;
  void Add(const json& row) {
    for (auto it = row.begin(); it != row.end(); ++it) {
      if (it->is_number()) {
        auto& s = sums[it.key()];
        s.first += it->get<double>();
        s.second += 1;
      }
    }
  }
  json Mean() const {
    json out;
    for (const auto& [key, s] : sums) out[key] = s.second > 0 ? s.first / s.second : 0.0;
    return out;
  }
};

double FieldValue(const PolyData& data, const std::string& name, double fallback) {
  for (const auto& [key, value] : data.field_values) {
    if (key == name) return value;
  }
  return fallback;
}

std::vector<Eigen::Vector3f> ToFloat(const std::vector<Eigen::Vector3d>& points) {
  std::vector<Eigen::Vector3f> out;
  out.reserve(points.size());
  for (const auto& p : points) out.push_back(p.cast<float>());
  return out;
}

double MedianOf(std::vector<double> values) { return Quantile(values, 0.5); }

// Median over the vertices of how far each moved from frame i − 1 to frame i of `paths`.
double MedianStep_mm(const std::vector<std::vector<Eigen::Vector3f>>& paths, size_t i) {
  std::vector<double> steps;
  for (size_t v = 0; v < paths[i].size() && v < paths[i - 1].size(); ++v) {
    steps.push_back((paths[i][v] - paths[i - 1][v]).norm() * 1e3);
  }
  return steps.empty() ? NAN : MedianOf(steps);
}

// For an output that `hair4d merge` joined from chunks (OUT/run.json "chunks"): at each seam
// (a later chunk's first frame b, and with overlap_frames W the W frames blended after it),
// the largest step of the tracked vertices over the seam's W + 1 frame steps (each step the
// median over the vertices of |v(f) − v(f−1)|), the truth's motion at that step, and the
// median of the same per-frame step over every frame step outside the seams; null when OUT
// has no chunks.
json ChunkBoundaries(const OutputFolder& out, const std::vector<int>& frames,
                     const std::vector<std::vector<Eigen::Vector3f>>& vertex_paths,
                     const std::vector<std::vector<Eigen::Vector3f>>& truth_paths) {
  const fs::path run_path = out.path() / "run.json";
  if (!fs::exists(run_path)) return nullptr;
  json run;
  try {
    run = json::parse(ReadFile(run_path));
  } catch (const json::parse_error&) {
    throw FormatError(run_path.string(), "malformed JSON");
  }
  if (!run.contains("chunks") || run["chunks"].size() < 2) return nullptr;
  const int w = run.value("overlap_frames", 0);
  std::map<int, int> seam_of;  // frame → the first frame of its seam
  for (size_t c = 1; c < run["chunks"].size(); ++c) {
    const int b = run["chunks"][c].value("first_frame", 0);
    for (int f = b; f <= b + w; ++f) seam_of[f] = b;
  }
  std::vector<double> motion;
  std::map<int, std::pair<double, double>> worst;  // seam → (largest step, truth's there)
  for (size_t i = 1; i < frames.size(); ++i) {
    if (frames[i] != frames[i - 1] + 1) continue;
    const double step = MedianStep_mm(vertex_paths, i);
    const auto seam = seam_of.find(frames[i]);
    if (seam == seam_of.end()) {
      motion.push_back(step);
    } else if (!worst.count(seam->second) || step > worst[seam->second].first) {
      worst[seam->second] = {step, MedianStep_mm(truth_paths, i)};
    }
  }
  const double typical = motion.empty() ? NAN : MedianOf(motion);
  json list = json::array();
  for (const auto& [b, step] : worst) {
    list.push_back({{"frame", b},
                    {"seam_frames", w + 1},
                    {"jump_median_mm", step.first},
                    {"true_motion_median_mm", step.second},
                    {"frame_motion_median_mm", typical},
                    {"ratio", step.first / typical}});
  }
  return list;
}

// The last scored frame's mesh with each vertex's displacement error since the first frame
// (what ScoreDisplacement takes the median of), for a look in ParaView at where it is.
PolyData DisplacementMesh(int first_frame, const std::pair<int, PolyData>& last,
                          const std::vector<Eigen::Vector3f>& first_vertices,
                          const std::vector<Eigen::Vector3f>& last_vertices,
                          const std::vector<Eigen::Vector3f>& first_truth,
                          const std::vector<Eigen::Vector3f>& last_truth) {
  PolyData mesh;
  mesh.points = last.second.points;
  mesh.triangles = last.second.triangles;
  PointArray error_mm{"displacement_error_mm", 1, PointArray::Type::kFloat32, {}};
  PointArray error{"displacement_error", 3, PointArray::Type::kFloat32, {}};
  PointArray truth{"true_displacement", 3, PointArray::Type::kFloat32, {}};
  PointArray match_mm{"truth_distance_mm", 1, PointArray::Type::kFloat32, {}};
  for (size_t i = 0; i < mesh.points.size(); ++i) {
    const Eigen::Vector3f dt = last_truth[i] - first_truth[i];
    const Eigen::Vector3f e = (last_vertices[i] - first_vertices[i]) - dt;
    error_mm.values.push_back(e.norm() * 1e3);
    match_mm.values.push_back((first_vertices[i] - first_truth[i]).norm() * 1e3);
    for (int k = 0; k < 3; ++k) {
      error.values.push_back(e[k]);
      truth.values.push_back(dt[k]);
    }
  }
  mesh.point_arrays = {error_mm, error, truth, match_mm};
  mesh.field_values = {{"frame", last.first}, {"first_frame", first_frame}};
  return mesh;
}

// The true hair points of frame `f` that `camera` sees at its pixel centres.
std::vector<Eigen::Vector3f> TrueHairPointsOf(const fs::path& truth_dir, const Camera& camera,
                                              int f) {
  const fs::path path = truth_dir / "depth" / camera.name / FrameFileName(f, ".exr");
  const ExrImage truth = ReadExr(path);
  const cv::Mat hair = HairMask(truth.Channel("hair", path.string()));
  return BackProjectDepth(camera, truth.Channel("Z", path.string()), hair);
}

// Temporal figures of OUT/sequence (issue "Temporal module"): constant topology,
// mesh accuracy and coverage beside the independent per-frame meshes, displacement error,
// jitter beside the truth's and the per-frame meshes', depth flicker.
json ScoreSequence(const OutputFolder& out, const fs::path& truth_dir, const Rig& rig,
                   const FrameRange& range, int accuracy_every, const ProgressFn& progress,
                   PolyData* displacement_mesh) {
  const std::vector<PvdEntry> entries = ReadPvd(out.PvdPath());
  std::vector<std::pair<int, PolyData>> frames;
  for (const PvdEntry& e : entries) {
    const int f = static_cast<int>(std::lround(e.time_s * rig.frame_rate_hz));
    if (f < range.first || f >= range.last) continue;
    frames.emplace_back(f, ReadPolyData(out.PvdPath().parent_path() / e.file));
  }
  if (frames.size() < 3) {
    throw IoError(out.PvdPath().parent_path().string(), "fewer than 3 tracked frames in the range");
  }
  // Topology and segments.
  bool constant = true;
  int segments = 1;
  for (size_t i = 1; i < frames.size(); ++i) {
    const PolyData& a = frames[i - 1].second;
    const PolyData& b = frames[i].second;
    if (a.triangles != b.triangles || a.points.size() != b.points.size()) constant = false;
    if (FieldValue(b, "segment", 0) != FieldValue(a, "segment", 0)) ++segments;
  }
  // The first segment: frames that share the first frame's topology.
  size_t segment_end = 1;
  while (segment_end < frames.size() &&
         frames[segment_end].second.triangles == frames[0].second.triangles &&
         frames[segment_end].second.points.size() == frames[0].second.points.size()) {
    ++segment_end;
  }

  auto strands_of = [&](int f) {
    return ReadPolyData(truth_dir / "strands" / FrameFileName(f, ".vtp"));
  };
  const PolyData first_truth = strands_of(frames[0].first);
  const StrandDistance first_index(first_truth.points, first_truth.lines, kStrandSpacing_m);
  const std::vector<Eigen::Vector3f> first_vertices = ToFloat(frames[0].second.points);
  const std::vector<int> match = MatchToTruth(first_vertices, first_index.index());
  std::vector<StrandSample> matched;
  for (int m : match) matched.push_back(first_index.samples().samples[m]);

  std::vector<std::vector<Eigen::Vector3f>> vertex_paths, truth_paths, independent_paths;
  std::vector<double> tracked_accuracy, independent_accuracy, flicker;
  std::vector<double> tracked_coverage, independent_coverage;
  cv::Mat previous_depth;
  const std::string ref = rig.cameras[0].name;
  for (size_t i = 0; i < segment_end; ++i) {
    if (progress) progress("eval sequence", static_cast<int>(i), static_cast<int>(segment_end));
    const int f = frames[i].first;
    const PolyData truth = strands_of(f);
    const std::vector<Eigen::Vector3f> vertices = ToFloat(frames[i].second.points);
    vertex_paths.push_back(vertices);
    truth_paths.push_back(LocateSamples(matched, truth.points, truth.lines));
    const fs::path mesh_path = out.MeshPath(f);
    if (fs::exists(mesh_path)) {
      const PolyData independent = ReadPolyData(mesh_path);
      const NearestNeighbors3d index(ToFloat(independent.points));
      std::vector<Eigen::Vector3f> path;
      for (const auto& n : index.Nearest(truth_paths.back())) {
        path.push_back(n.index >= 0 ? ToFloat({independent.points[n.index]})[0]
                                    : Eigen::Vector3f::Zero());
      }
      independent_paths.push_back(path);
      if (static_cast<int>(i) % accuracy_every == 0 || i + 1 == segment_end) {
        const StrandDistance index_t(truth.points, truth.lines, kStrandSpacing_m);
        // Accuracy, and coverage of what the reference view sees: the accuracy alone would
        // reward a mesh that keeps only its best vertices.
        const std::vector<Eigen::Vector3f> seen = TrueHairPointsOf(truth_dir, rig.cameras[0], f);
        const CloudScores tracked = ScorePointCloud(vertices, {}, seen, index_t);
        const CloudScores alone = ScorePointCloud(ToFloat(independent.points), {}, seen, index_t);
        tracked_accuracy.push_back(tracked.accuracy_median_mm);
        independent_accuracy.push_back(alone.accuracy_median_mm);
        tracked_coverage.push_back(tracked.completeness_5mm);
        independent_coverage.push_back(alone.completeness_5mm);
      }
    }
    const fs::path depth_path = out.DepthPath(0, f);
    if (fs::exists(depth_path)) {
      const cv::Mat depth = ReadDepthMap(depth_path).depth_m;
      if (!previous_depth.empty()) {
        double sum = 0;
        long n = 0;
        for (int y = 0; y < depth.rows; ++y) {
          for (int x = 0; x < depth.cols; ++x) {
            const float a = depth.at<float>(y, x), b = previous_depth.at<float>(y, x);
            if (std::isfinite(a) && std::isfinite(b)) {
              sum += std::abs(a - b);
              ++n;
            }
          }
        }
        if (n > 0) flicker.push_back(sum / n * 1e3);
      }
      previous_depth = depth;
    }
  }
  const DisplacementScores d = ScoreDisplacement(first_vertices, vertex_paths.back(),
                                                 truth_paths.front(), truth_paths.back());
  *displacement_mesh =
      DisplacementMesh(frames[0].first, frames[segment_end - 1], first_vertices,
                       vertex_paths.back(), truth_paths.front(), truth_paths.back());
  // The displacement error split along the reference camera's axis (depth)
  // and across it (image plane): image tracks see the second, depth maps the first.
  std::vector<double> error_depth, error_across;
  {
    const Camera& camera = rig.cameras[0];
    for (size_t i = 0; i < first_vertices.size() && i < vertex_paths.back().size(); ++i) {
      const Eigen::Vector3d dv = (vertex_paths.back()[i] - first_vertices[i]).cast<double>();
      const Eigen::Vector3d dt = (truth_paths.back()[i] - truth_paths.front()[i]).cast<double>();
      const Eigen::Vector3d e = camera.R * (dv - dt);
      error_depth.push_back(std::abs(e.z()) * 1e3);
      error_across.push_back(e.head<2>().norm() * 1e3);
    }
  }
  auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return v.empty() ? NAN : s / v.size();
  };
  json result = {{"frames", frames.size()},
                 {"topology_constant", constant},
                 {"segments", segments},
                 {"first_segment_frames", segment_end},
                 {"displacement_after_frames", segment_end - 1},
                 {"displacement_error_median_mm", d.median_error_mm},
                 {"displacement_error_p90_mm", d.p90_error_mm},
                 {"true_motion_median_mm", d.median_true_motion_mm},
                 {"tracked_motion_median_mm", d.median_tracked_motion_mm},
                 {"followed_share_median", d.median_followed_share},
                 {"displacement_error_depth_median_mm", MedianOf(error_depth)},
                 {"displacement_error_across_median_mm", MedianOf(error_across)},
                 {"vertex_to_truth_median_mm", d.median_match_distance_mm},
                 {"jitter_mm", MeanJitter(vertex_paths) * 1e3},
                 {"jitter_truth_mm", MeanJitter(truth_paths) * 1e3},
                 {"jitter_independent_mm", MeanJitter(independent_paths) * 1e3},
                 {"mesh_accuracy_median_mm", mean(tracked_accuracy)},
                 {"independent_mesh_accuracy_median_mm", mean(independent_accuracy)},
                 {"mesh_coverage_5mm", mean(tracked_coverage)},
                 {"independent_mesh_coverage_5mm", mean(independent_coverage)},
                 {"vertices", first_vertices.size()},
                 {"depth_flicker_mean_mm", mean(flicker)},
                 {"flicker_reference", ref}};
  std::vector<int> tracked_frames;
  for (size_t i = 0; i < segment_end; ++i) tracked_frames.push_back(frames[i].first);
  // Over time: the displacement error since the first frame, and the jitter of the window
  // of three frames centred on each frame (null at the ends), beside the truth's.
  json per_frame = json::array();
  for (size_t i = 0; i < segment_end; ++i) {
    const DisplacementScores di =
        ScoreDisplacement(first_vertices, vertex_paths[i], truth_paths.front(), truth_paths[i]);
    json row = {{"frame", frames[i].first},
                {"displacement_error_median_mm", di.median_error_mm},
                {"true_motion_median_mm", di.median_true_motion_mm},
                {"jitter_mm", nullptr},
                {"jitter_truth_mm", nullptr}};
    if (i > 0 && i + 1 < segment_end) {
      row["jitter_mm"] =
          MeanJitter({vertex_paths[i - 1], vertex_paths[i], vertex_paths[i + 1]}) * 1e3;
      row["jitter_truth_mm"] =
          MeanJitter({truth_paths[i - 1], truth_paths[i], truth_paths[i + 1]}) * 1e3;
    }
    per_frame.push_back(row);
  }
  result["frames_over_time"] = per_frame;
  const json boundaries = ChunkBoundaries(out, tracked_frames, vertex_paths, truth_paths);
  if (!boundaries.is_null()) result["chunk_boundaries"] = boundaries;
  return result;
}

// The true hair points of frame `f` seen at the pixel centres of any of the rig's cameras:
// the union of each camera's back-projected true depth at its true hair pixels.
std::vector<Eigen::Vector3f> TrueHairPoints(const fs::path& truth_dir, const Rig& rig, int f) {
  std::vector<Eigen::Vector3f> points;
  for (const Camera& camera : rig.cameras) {
    const std::vector<Eigen::Vector3f> seen = TrueHairPointsOf(truth_dir, camera, f);
    points.insert(points.end(), seen.begin(), seen.end());
  }
  return points;
}

// The fused oriented points OUT/points/<frame>.vtp of each frame of `range` that has them.
json ScoreFusedPoints(const OutputFolder& out, const fs::path& truth_dir, const Rig& rig,
                      const FrameRange& range, const ProgressFn& progress,
                      std::vector<std::string>& warnings) {
  MeanOf mean;
  json frames = json::array();
  int missing = 0;
  for (int f = range.first; f < range.last; ++f) {
    if (progress) progress("eval points", f - range.first, range.size());
    const fs::path path = out.PointsPath(f);
    if (!fs::exists(path)) {
      ++missing;
      continue;
    }
    const OrientedPoints cloud = out.ReadPoints(f);
    const PolyData strands = ReadPolyData(truth_dir / "strands" / FrameFileName(f, ".vtp"));
    const StrandDistance strand_index(strands.points, strands.lines, kStrandSpacing_m);
    const json figures = CloudJson(ScorePointCloud(
        cloud.positions, cloud.directions, TrueHairPoints(truth_dir, rig, f), strand_index));
    mean.Add(figures);
    json row = {{"frame", f}};
    row.update(figures);
    frames.push_back(row);
  }
  if (missing > 0) {
    warnings.push_back("points: " + std::to_string(missing) + " frames have no fused points");
  }
  json summary = mean.Mean();
  summary["frames"] = frames.size();
  return {{"summary", summary}, {"frames", frames}};
}

// ---- hair strands (OUT/strands/)

// The active strands of a frame's strand set, as the strand scores take them.
std::vector<ScoredStrand> ActiveStrands(const StrandSet& set) {
  std::vector<ScoredStrand> active;
  for (const Strand& strand : set.strands) {
    if (strand.active) active.push_back({strand.id, strand.points});
  }
  return active;
}

// What the rig's cameras see at their pixel centres in frame `f`: every valid pixel of every
// camera's true depth map, back-projected.
SeenPoints SeenByTheRig(const fs::path& truth_dir, const Rig& rig, int f) {
  SeenPoints seen;
  for (const Camera& camera : rig.cameras) {
    const fs::path path = truth_dir / "depth" / camera.name / FrameFileName(f, ".exr");
    AddSeenPoints(camera, ReadDepthMap(path).depth_m, &seen);
  }
  return seen;
}

json StrandScoresJson(const StrandFrameScores& s) {
  return {{"length_total_mm", Num(s.length_total_mm)},
          {"length_median_mm", Num(s.length_median_mm)},
          {"length_p90_mm", Num(s.length_p90_mm)},
          {"precision_2mm_20deg", Num(s.precision)},
          {"truth_length_mm", Num(s.truth_length_mm)},
          {"truth_visible_length_mm", Num(s.truth_visible_length_mm)},
          {"truth_visible_share", Num(s.truth_visible_share)},
          {"recall_2mm_20deg", Num(s.recall)},
          {"f_score_2mm_20deg", Num(s.f_score)}};
}

// The strands' figures over time, frame after frame: ids, displacement error, jitter.
struct StrandTimeline {
  StrandFollower follower;
  std::set<int> ids;         // every id of the files so far
  std::set<int> active_ids;  // the active strands' ids of the last frame
  double jitter_sum_m = 0, truth_jitter_sum_m = 0;
  long jitter_points = 0;

  json Add(const StrandSet& set, const std::vector<ScoredStrand>& active,
           const StrandTruth& truth) {
    // A strand may leave the files once retired (inactive), never while active.
    std::set<int> ids_now, active_now;
    for (const Strand& strand : set.strands) {
      ids_now.insert(strand.id);
      if (strand.active) active_now.insert(strand.id);
    }
    int dropped = 0;
    for (int id : active_ids) dropped += ids_now.count(id) == 0 ? 1 : 0;
    active_ids = std::move(active_now);
    ids.insert(ids_now.begin(), ids_now.end());

    const StrandFollower::Frame followed = follower.Add(set.frame, active, truth);
    if (!followed.window.empty()) {
      // MeanJitter of the frame's window, weighted by its points: over the whole sequence,
      // the mean |second difference| of every strand point path, as for mesh vertices.
      const long n = static_cast<long>(followed.window[1].size());
      jitter_sum_m += MeanJitter(followed.window) * n;
      truth_jitter_sum_m += MeanJitter(followed.truth_window) * n;
      jitter_points += n;
    }
    json row = {{"new_strands", followed.new_strands},
                {"dropped_ids", dropped},
                {"point_count_changes", followed.point_count_changes},
                {"displacement_points", followed.first.size()}};
    if (!followed.first.empty()) {
      const DisplacementScores d = ScoreDisplacement(followed.first, followed.current,
                                                     followed.first_truth, followed.current_truth);
      row["displacement_error_median_mm"] = Num(d.median_error_mm);
      row["displacement_error_p90_mm"] = Num(d.p90_error_mm);
      row["true_motion_median_mm"] = Num(d.median_true_motion_mm);
    }
    return row;
  }

  json Jitter(double sum_m) const {
    return jitter_points > 0 ? json(sum_m / jitter_points * 1e3) : json(nullptr);
  }
};

// Pictures of frame `f`'s active strands over each camera's input image.
void AddStrandImages(CaptureReader& capture, const Rig& rig, int f,
                     const std::vector<ScoredStrand>& active, std::vector<EvalImage>& images) {
  const FrameSet input = capture.Read(f);
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    images.push_back({rig.cameras[c].name, f, "strands",
                      RenderStrandImage(rig.cameras[c], input.images[c], active)});
  }
}

// The summary of the strand frames `rows`: means over frames of each figure, the id facts
// summed, the last frame's displacement error, the jitter over the whole sequence.
json StrandSummary(const json& rows, const StrandTimeline& timeline) {
  MeanOf mean;
  int empty_frames = 0, new_strands = 0, dropped = 0, changes = 0;
  for (const json& row : rows) {
    json figures = row;
    figures.erase("frame");
    mean.Add(figures);
    empty_frames += row["active_strands"].get<int>() == 0 ? 1 : 0;
    new_strands += row["new_strands"].get<int>();
    dropped += row["dropped_ids"].get<int>();
    changes += row["point_count_changes"].get<int>();
  }
  json summary = mean.Mean();
  summary["frames"] = rows.size();
  summary["empty_frames"] = empty_frames;
  summary["strand_ids"] = timeline.ids.size();
  summary["new_strands"] = new_strands;
  summary["dropped_ids"] = dropped;
  summary["point_count_changes"] = changes;
  summary["ids_constant"] = dropped == 0 && changes == 0;
  if (!rows.empty()) {
    const json& last = rows.back();
    summary["last_frame"] = last["frame"];
    summary["displacement_error_last_median_mm"] =
        last.value("displacement_error_median_mm", json());
    summary["displacement_error_last_p90_mm"] = last.value("displacement_error_p90_mm", json());
    summary["true_motion_last_median_mm"] = last.value("true_motion_median_mm", json());
  }
  summary["jitter_mm"] = timeline.Jitter(timeline.jitter_sum_m);
  summary["jitter_truth_mm"] = timeline.Jitter(timeline.truth_jitter_sum_m);
  summary["match_distance_mm"] = kStrandMatchDistance_m * 1e3;
  summary["match_angle_deg"] = kStrandMatchAngle_deg;
  return summary;
}

// The strands OUT/strands/strands_NNNNNN.vtp of each frame of `range` that has them, and
// their pictures (the first and last frame, or every frame when asked).
json ScoreStrands(const EvalRequest& args, const OutputFolder& folder, const FrameRange& range,
                  const ProgressFn& progress, EvalResult* result) {
  const fs::path truth_dir = args.capture / "groundtruth";
  std::vector<int> frames;
  for (int f : folder.StrandFramesOnDisk()) {
    if (f >= range.first && f < range.last) frames.push_back(f);
  }
  std::optional<CaptureReader> input;  // the capture's images, opened for the first picture
  StrandTimeline timeline;
  json rows = json::array();
  for (size_t i = 0; i < frames.size(); ++i) {
    if (progress) progress("eval strands", static_cast<int>(i), static_cast<int>(frames.size()));
    const int f = frames[i];
    const StrandSet set = folder.ReadStrands(f);
    const std::vector<ScoredStrand> active = ActiveStrands(set);
    const PolyData strands = ReadPolyData(truth_dir / "strands" / FrameFileName(f, ".vtp"));
    const StrandTruth truth =
        MakeStrandTruth(strands.points, strands.lines, SeenByTheRig(truth_dir, folder.rig(), f));
    json row = {{"frame", f}, {"strands", set.strands.size()}, {"active_strands", active.size()}};
    row.update(StrandScoresJson(ScoreStrandFrame(active, truth)));
    row.update(timeline.Add(set, active, truth));
    rows.push_back(row);
    if (i == 0 || i + 1 == frames.size() || args.error_images_every_frame) {
      if (!input) input = CaptureReader::Open(args.capture);
      AddStrandImages(*input, folder.rig(), f, active, result->images);
    }
  }
  const int missing = range.size() - static_cast<int>(frames.size());
  if (missing > 0) {
    result->report["warnings"].push_back("strands: " + std::to_string(missing) +
                                         " frames have no strand file");
  }
  return {{"summary", StrandSummary(rows, timeline)}, {"frames", rows}};
}

// The head pose track of `hair4d head` (OUT/head/head_pose.json, docs/FORMATS.md): frame ->
// world_from_head, or nullopt for a frame with "pose": null. FormatError naming the file and
// the frame for anything else.
std::map<int, std::optional<Eigen::Isometry3d>> ReadEstimatedHeadPoses(const fs::path& path) {
  std::map<int, std::optional<Eigen::Isometry3d>> poses;
  for (const HeadPoseRecord& r : ReadHeadPoseFile(path).frames) poses[r.frame] = r.pose;
  return poses;
}

// The true head pose of frame f (groundtruth/head/<f>.json, written by `hair4d synth`).
Eigen::Isometry3d ReadTrueHeadPose(const fs::path& path) {
  json j;
  try {
    j = json::parse(ReadFile(path));
    Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
    for (int row = 0; row < 3; ++row)
      for (int col = 0; col < 3; ++col) p.linear()(row, col) = j.at("R").at(row).at(col);
    for (int k = 0; k < 3; ++k) p.translation()(k) = j.at("t_m").at(k);
    return p;
  } catch (const json::exception& e) {
    throw FormatError(path.string(), std::string("not a head truth file: ") + e.what());
  }
}

// Head pose error of OUT/head/head_pose.json against groundtruth/head/ over `range`.
json ScoreHeadPose(const fs::path& estimate_path, const fs::path& truth_dir,
                   const FrameRange& range) {
  const std::map<int, std::optional<Eigen::Isometry3d>> estimated =
      ReadEstimatedHeadPoses(estimate_path);
  std::vector<HeadPoseSample> samples;
  int missing = 0;
  for (int f = range.first; f < range.last; ++f) {
    const fs::path truth_path = truth_dir / "head" / FrameFileName(f, ".json");
    if (!fs::exists(truth_path)) {
      throw IoError(truth_path.string(),
                    "no true head pose for this frame (resume `hair4d synth` on the capture to "
                    "write groundtruth/head/)");
    }
    HeadPoseSample sample;
    sample.frame = f;
    sample.truth = ReadTrueHeadPose(truth_path);
    const auto it = estimated.find(f);
    if (it == estimated.end()) {
      ++missing;
    } else {
      sample.estimate = it->second;
    }
    samples.push_back(sample);
  }
  const HeadPoseScores s = ScoreHeadPoses(samples);
  json rows = json::array();
  for (const HeadPoseFrameError& e : s.frames) {
    rows.push_back({{"frame", e.frame},
                    {"rotation_error_deg", e.rotation_error_deg},
                    {"position_error_mm", e.position_error_mm},
                    {"true_rotation_deg", e.true_rotation_deg}});
  }
  json summary = {{"frames", samples.size()},
                  {"frames_with_pose", s.frames_with_pose},
                  {"frames_without_pose", s.frames_without_pose},
                  {"frames_not_in_file", missing},
                  {"reference_frame", s.reference_frame ? json(*s.reference_frame) : json()},
                  {"rotation_error_median_deg", Num(s.rotation_error_median_deg)},
                  {"rotation_error_p90_deg", Num(s.rotation_error_p90_deg)},
                  {"rotation_error_max_deg", Num(s.rotation_error_max_deg)},
                  {"position_error_median_mm", Num(s.position_error_median_mm)},
                  {"position_error_p90_mm", Num(s.position_error_p90_mm)},
                  {"position_error_max_mm", Num(s.position_error_max_mm)},
                  {"true_rotation_median_deg", Num(s.true_rotation_median_deg)}};
  return {{"summary", summary}, {"frames", rows}};
}

}  // namespace

EvalResult ScoreReconstruction(const EvalRequest& args, const ProgressFn& progress) {
  const fs::path capture(args.capture), out(args.out);
  const Rig rig = ReadRigJson(capture / "rig.json");
  const OutputFolder folder(out, rig);
  const fs::path truth_dir = capture / "groundtruth";
  if (!fs::is_directory(truth_dir)) {
    throw IoError(truth_dir.string(), "no ground truth here: eval needs a synthetic capture");
  }
  std::vector<std::string> references;
  const fs::path head_pose_path = out / "head" / "head_pose.json";
  const bool head_pose = fs::exists(head_pose_path) && fs::is_directory(truth_dir / "head");
  const auto no_head_truth = [&] {
    return IoError((truth_dir / "head").string(),
                   "no true head poses to score " + head_pose_path.string() +
                       " against (resume `hair4d synth` on the capture with its options to "
                       "write them)");
  };
  if (args.sequence_only) {
    if (!fs::exists(folder.PvdPath())) {
      throw IoError(folder.PvdPath().string(),
                    "no tracked sequence to evaluate (run `hair4d "
                    "track` or `hair4d run` first)");
    }
  } else if (!args.reference.empty()) {
    if (!rig.FindCamera(args.reference)) {
      throw OptionsError("--reference", "camera '" + args.reference + "' is not in " +
                                            (capture / "rig.json").string());
    }
    references.push_back(args.reference);
  } else {
    for (int c : folder.ReferencesOnDisk()) references.push_back(rig.cameras[c].name);
    // A head pose track alone is scored too (a `hair4d head` output).
    if (references.empty() && !head_pose) {
      if (fs::exists(head_pose_path)) throw no_head_truth();
      throw IoError((out / "depth").string(), "no depth maps of any rig camera to evaluate");
    }
  }

  // Frame count from the ground-truth strands.
  int frame_count = 0;
  while (fs::exists(truth_dir / "strands" / FrameFileName(frame_count, ".vtp"))) ++frame_count;
  if (frame_count == 0) {
    throw IoError((truth_dir / "strands").string(), "no ground-truth strand files");
  }
  const FrameRange range = ParseFrameRange(args.frames, frame_count);

  EvalResult result;
  json& report = result.report;
  report["capture"] = fs::absolute(capture).string();
  report["reconstruction"] = fs::absolute(out).string();
  report["strand_spacing_m"] = kStrandSpacing_m;
  const int total = range.size() * static_cast<int>(references.size());
  int done = 0;
  for (const std::string& ref : references) {
    const int cam_index = *rig.FindCamera(ref);
    const Camera& camera = rig.cameras[cam_index];
    MeanOf recon_mean, smooth_mean, orient_mean, orient_smooth_mean, direction_mean;
    json frames = json::array();
    int missing = 0;
    for (int f = range.first; f < range.last; ++f) {
      if (progress) progress("eval", done++, total);
      const fs::path depth_path = folder.DepthPath(cam_index, f);
      if (!fs::exists(depth_path)) {
        ++missing;
        continue;
      }
      const DepthMapFile recon = ReadDepthMap(depth_path);
      const fs::path truth_path = truth_dir / "depth" / ref / FrameFileName(f, ".exr");
      const ExrImage truth = ReadExr(truth_path);
      const cv::Mat& true_z = truth.Channel("Z", truth_path.string());
      const cv::Mat hair = HairMask(truth.Channel("hair", truth_path.string()));
      if (recon.depth_m.size() != true_z.size()) {
        throw MismatchError(depth_path.string(),
                            "size differs from the ground truth " + truth_path.string());
      }
      const PolyData strands = ReadPolyData(truth_dir / "strands" / FrameFileName(f, ".vtp"));
      const StrandDistance strand_index(strands.points, strands.lines, kStrandSpacing_m);

      json row;
      row["frame"] = f;
      row["reconstruction"] =
          ScoresJson(ScoreDepthMap(camera, recon.depth_m, true_z, hair, strand_index));
      row["smoothed_truth_5x5"] = ScoresJson(
          ScoreDepthMap(camera, MedianSmoothedTruth(true_z, hair, 5), true_z, hair, strand_index));
      recon_mean.Add(row["reconstruction"]);
      smooth_mean.Add(row["smoothed_truth_5x5"]);
      const bool images = frames.empty() || args.error_images_every_frame;
      if (images) {
        result.images.push_back({ref, f, "depth_error",
                                 RenderErrorImage(DepthErrorMapMm(recon.depth_m, true_z, hair),
                                                  kDepthErrorFullScale_mm, "mm")});
      }

      const fs::path direction_path = folder.DirectionPath(cam_index, f);
      if (fs::exists(direction_path)) {
        const cv::Mat error_deg = DirectionErrorMapDeg(
            camera, recon.depth_m, ReadDirectionFor(direction_path, recon.depth_m.size()),
            strand_index);
        row["direction"] = DirectionJson(SummarizeDirectionErrors(FiniteValues(error_deg)));
        direction_mean.Add(row["direction"]);
        if (images) {
          result.images.push_back(
              {ref, f, "direction_error",
               RenderErrorImage(error_deg, kDirectionErrorFullScale_deg, "deg")});
        }
      }

      const fs::path orient_path = folder.OrientationPath(cam_index, f);
      const fs::path true_orient_path = truth_dir / "orientation" / ref / FrameFileName(f, ".exr");
      if (fs::exists(orient_path) && fs::exists(true_orient_path)) {
        const OrientationFile est = ReadOrientationField(orient_path);
        const ExrImage t = ReadExr(true_orient_path);
        const cv::Mat& true_re = t.Channel("orientation.re", true_orient_path.string());
        const cv::Mat& true_im = t.Channel("orientation.im", true_orient_path.string());
        row["orientation"] = OrientationJson(
            ScoreOrientation(est.re, est.im, est.confidence, true_re, true_im, hair));
        orient_mean.Add(row["orientation"]);
        const SmoothedOrientation smoothed = BoxSmoothedTrueOrientation(true_re, true_im, hair, 5);
        row["orientation_smoothed_truth_5x5"] = OrientationJson(
            ScoreOrientation(smoothed.re, smoothed.im, smoothed.coherence, true_re, true_im, hair));
        orient_smooth_mean.Add(row["orientation_smoothed_truth_5x5"]);
      }
      frames.push_back(row);
    }
    if (frames.empty()) {
      throw IoError(folder.DepthPath(cam_index, 0).parent_path().string(),
                    "no depth maps in frames " + std::to_string(range.first) + ":" +
                        std::to_string(range.last));
    }
    if (missing > 0) {
      report["warnings"].push_back(ref + ": " + std::to_string(missing) +
                                   " frames have no depth map");
    }
    json summary = {{"frames", frames.size()},
                    {"reconstruction", recon_mean.Mean()},
                    {"smoothed_truth_5x5", smooth_mean.Mean()}};
    if (!orient_mean.sums.empty()) {
      summary["orientation"] = orient_mean.Mean();
      summary["orientation_smoothed_truth_5x5"] = orient_smooth_mean.Mean();
    }
    if (!direction_mean.sums.empty()) summary["direction"] = direction_mean.Mean();
    report["references"][ref] = {{"summary", summary}, {"frames", frames}};
  }
  if (!args.sequence_only && fs::is_directory(folder.PointsPvdPath().parent_path())) {
    std::vector<std::string> warnings;
    report["fused_points"] = ScoreFusedPoints(folder, truth_dir, rig, range, progress, warnings);
    for (const std::string& w : warnings) report["warnings"].push_back(w);
  }
  if (args.score_strands && !args.sequence_only &&
      fs::is_directory(folder.StrandsPvdPath().parent_path())) {
    json strands = ScoreStrands(args, folder, range, progress, &result);
    report["strands"] = std::move(strands);
  }
  if (head_pose) {
    report["head_pose"] = ScoreHeadPose(head_pose_path, truth_dir, range);
  } else if (fs::exists(head_pose_path)) {
    report["warnings"].push_back(head_pose_path.string() +
                                 ": not scored: the capture has no groundtruth/head/ (resume "
                                 "`hair4d synth` on it with its options to write it)");
  }
  if (fs::exists(folder.PvdPath())) {
    report["sequence"] = ScoreSequence(folder, truth_dir, rig, range, args.accuracy_every, progress,
                                       &result.displacement_mesh.emplace());
  }
  return result;
}

fs::path EvalImagePath(const fs::path& dir, const EvalImage& image) {
  return dir / image.camera / (FrameFileName(image.frame, "") + "_" + image.name + ".png");
}

void WriteEvalImages(const fs::path& dir, const std::vector<EvalImage>& images) {
  for (const EvalImage& image : images) WriteImage(EvalImagePath(dir, image), image.image);
}

}  // namespace hair4d
