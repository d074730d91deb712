#include "apps/track_cli.h"

#include <CLI/CLI.hpp>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "core/mesh/depth_mesh.h"
#include "core/util/error.h"
#include "core/util/file_util.h"
#include "core/util/timer.h"
#include "temporal/state_codec.h"

namespace hair4d::apps {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// "WS4H" up to the anchor frame's addition; "WS4I" since.
constexpr uint32_t kOldWriterStateMagic = 0x48345357;
constexpr uint32_t kWriterStateMagic = 0x49345357;
constexpr double kConfidenceResidual_m = 0.001;     // confidence = exp(-residual / this)

SequenceTrackerOptions TrackerOptions(const TrackArgs& args) {
  SequenceTrackerOptions o;
  o.fit.graph.node_spacing_m = args.node_spacing_m;
  o.template_options.edge_m = args.template_edge_m;
  o.fit.num_threads = args.threads;
  o.fit.ray_weight = args.ray_weight;
  o.keyframe_unmatched_margin = args.unmatched_margin;
  o.detail_smoothing = args.detail_smoothing;
  o.tracked_stages = args.tracked_stages;
  o.fit.fit_vertex_stride = args.fit_stride;
  o.Validate();
  return o;
}

TrajectoryFilterOptions FilterOptions(const TrackArgs& args) {
  TrajectoryFilterOptions o;
  o.radius_frames = args.filter_radius;
  o.Validate();
  return o;
}

}  // namespace

void AddTrackOptions(CLI::App* app, TrackArgs* args) {
  app->add_option("--node-spacing", args->node_spacing_m,
                  "Deformation-graph node spacing, metres (0.002-0.05)")
      ->check(CLI::Range(0.002, 0.05));
  app->add_option("--template-edge", args->template_edge_m,
                  "Template edge length, metres (0.0005-0.02)")
      ->check(CLI::Range(0.0005, 0.02));
  app->add_option("--filter-radius", args->filter_radius,
                  "Trajectory de-noising half-window, frames (0 = off, up to 10)")
      ->check(CLI::Range(0, 10));
  app->add_option("--sample-stride", args->sample_stride,
                  "Depth pixels used as fitting targets: every n-th in x and y (1-16)")
      ->check(CLI::Range(1, 16));
  app->add_flag("!--no-image-tracks", args->image_tracks,
                "Fit to the depth samples only: no viewing rays from image tracks of the vertices");
  app->add_flag("!--no-key-anchor", args->key_anchor,
                "Chain image tracks frame to frame only: no re-track from an anchor frame");
  app->add_option("--ray-stride", args->ray_stride,
                  "Image tracks of every n-th template vertex (1-64)")
      ->check(CLI::Range(1, 64));
  app->add_option("--key-agreement-px", args->key_agreement_px,
                  "Keep a re-track from the anchor frame when it lands this close to the chained track, "
                  "pixels (0.1-20)")
      ->check(CLI::Range(0.1, 20.0));
  app->add_option("--anchor-refresh", args->anchor_refresh,
                  "Move the image tracks' anchor frame to the current frame when fewer than this "
                  "share of the rays re-track from it (0 = never, up to 1)")
      ->check(CLI::Range(0.0, 1.0));
  app->add_option("--unmatched-margin", args->unmatched_margin,
                  "A key-frame starts when the share of vertices without depth exceeds max(0.35, the "
                  "share the last key-frame reached + this), [0, 1]")
      ->check(CLI::Range(0.0, 1.0));
  app->add_flag("--template-all-views", args->template_all_views,
                "With several reference views: build the template from all their depth meshes "
                "(default: the first reference view's only; every view's depth is fitted either way)");
  app->add_option("--multiview-px", args->multiview_px,
                  "Drop image tracks whose rays from different views miss each other by more than "
                  "this, pixels (0 = keep all; up to 20)")
      ->check(CLI::Range(0.0, 20.0));
  app->add_option("--ray-weight", args->ray_weight,
                  "Weight of a viewing ray against a depth sample's point-to-plane term (0-100)")
      ->check(CLI::Range(0.0, 100.0));
  app->add_option("--detail-smoothing", args->detail_smoothing,
                  "Share of a frame's own per-vertex detail step in the running detail offset the "
                  "output carries (1 = the raw step of each frame; (0, 1])")
      ->check(CLI::Range(1e-3, 1.0));
  app->add_option("--tracked-stages", args->tracked_stages,
                  "Stiffness stages of the fit on a frame tracked from the last one: the last n of 3 "
                  "(key-frames use all 3), 1-3")
      ->check(CLI::Range(1, 3));
  app->add_option("--fit-stride", args->fit_stride,
                  "Every n-th matched template vertex is a depth residual of the graph fit (1-16; "
                  "a larger n is faster and leans more on the image tracks)")
      ->check(CLI::Range(1, 16));
}

json TrackArgsJson(const TrackArgs& a) {
  return {{"node_spacing_m", a.node_spacing_m},
          {"template_edge_m", a.template_edge_m},
          {"filter_radius", a.filter_radius},
          {"sample_stride", a.sample_stride},
          {"image_tracks", a.image_tracks},
          {"ray_weight", a.ray_weight},
          {"key_anchor", a.key_anchor},
          {"ray_stride", a.ray_stride},
          {"multiview_px", a.multiview_px},
          {"key_agreement_px", a.key_agreement_px},
          {"anchor_refresh", a.anchor_refresh},
          {"template_all_views", a.template_all_views},
          {"unmatched_margin", a.unmatched_margin},
          {"detail_smoothing", a.detail_smoothing},
          {"tracked_stages", a.tracked_stages},
          {"fit_stride", a.fit_stride}};
}

SequenceWriter::SequenceWriter(const fs::path& out, double frame_rate_hz, const TrackArgs& args,
                               CaptureReader* capture)
    : dir_(out / "sequence"),
      frame_rate_hz_(frame_rate_hz),
      tracker_(TrackerOptions(args)),
      filter_(FilterOptions(args)),
      capture_(capture),
      image_tracks_(args.image_tracks && capture != nullptr),
      key_anchor_(args.key_anchor),
      template_all_views_(args.template_all_views),
      anchor_refresh_(args.anchor_refresh) {
  track_options_.vertex_stride = args.ray_stride;
  track_options_.max_multiview_px = args.multiview_px;
  track_options_.max_key_disagreement_px = args.key_agreement_px;
  track_options_.Validate();
  sample_options_.stride_px = args.sample_stride;
  EnsureWritableDirectory(dir_);
  const fs::path state_path = dir_ / "tracker_state.bin";
  if (!fs::exists(state_path)) return;
  const std::string bytes = ReadFile(state_path);
  internal::StateReader r(bytes, state_path.string());
  const uint32_t magic = r.Get<uint32_t>();
  if (magic == kOldWriterStateMagic) {
    throw FormatError(state_path.string(),
                      "tracking state of an older hair4d (no anchor frame); delete the sequence/ "
                      "folder to track afresh");
  }
  if (magic != kWriterStateMagic) {
    throw FormatError(state_path.string(), "not a hair4d tracking state; delete it to start afresh");
  }
  last_frame_ = r.Get<int32_t>();
  tracker_.LoadState(r.GetString(), state_path.string());
  filter_.LoadState(r.GetString(), state_path.string());
  const uint64_t n = r.Get<uint64_t>();
  for (uint64_t i = 0; i < n; ++i) {
    PvdEntry e;
    e.time_s = r.Get<double>();
    e.file = r.GetString();
    entries_.push_back(e);
  }
  const std::string last = r.GetString();
  if (!last.empty()) {
    internal::StateReader lr(last, state_path.string());
    last_written_ = internal::GetTrackedFrame(&lr);
  }
  anchor_frame_ = r.Get<int32_t>();
  anchor_vertices_ = r.GetPoints();
}

fs::path SequenceWriter::FramePath(int frame) const {
  return dir_ / ("hair_" + FrameFileName(frame, ".vtp"));
}

fs::path SequenceWriter::PvdPath() const { return dir_ / "hair.pvd"; }

void SequenceWriter::Emit(const TrackedFrame& frame) {
  PolyData data;
  data.points = frame.vertices;
  data.triangles = frame.triangles;
  const std::vector<Eigen::Vector3d> normals = VertexNormals(frame.vertices, frame.triangles);
  PointArray ids{"vertex_id", 1, PointArray::Type::kInt32, {}};
  PointArray normal{"normal", 3, PointArray::Type::kFloat32, {}};
  PointArray confidence{"confidence", 1, PointArray::Type::kFloat32, {}};
  PointArray velocity{"velocity", 3, PointArray::Type::kFloat32, {}};
  const bool same_topology = !last_written_.vertices.empty() &&
                             last_written_.segment == frame.segment &&
                             last_written_.frame == frame.frame - 1 &&
                             last_written_.vertices.size() == frame.vertices.size();
  for (size_t v = 0; v < frame.vertices.size(); ++v) {
    ids.values.push_back(frame.vertex_ids[v]);
    for (int c = 0; c < 3; ++c) normal.values.push_back(normals[v][c]);
    const double r = v < frame.vertex_residual_m.size() ? frame.vertex_residual_m[v] : NAN;
    confidence.values.push_back(std::isfinite(r) ? std::exp(-r / kConfidenceResidual_m) : 0.0);
    const Eigen::Vector3d vel = same_topology
                                    ? Eigen::Vector3d((frame.vertices[v] - last_written_.vertices[v]) * frame_rate_hz_)
                                    : Eigen::Vector3d::Zero();
    for (int c = 0; c < 3; ++c) velocity.values.push_back(vel[c]);
  }
  data.point_arrays = {ids, normal, confidence, velocity};
  data.field_values = {{"frame", frame.frame},
                       {"time_s", frame.frame / frame_rate_hz_},
                       {"key_frame", frame.key_frame ? 1.0 : 0.0},
                       {"segment", frame.segment}};
  WritePolyData(FramePath(frame.frame), data);
  entries_.push_back({frame.frame / frame_rate_hz_, FramePath(frame.frame).filename().string()});
  last_written_ = frame;
}

void SequenceWriter::SaveState() const {
  internal::StateWriter w;
  w.Put(kWriterStateMagic);
  w.Put<int32_t>(last_frame_.value_or(-1));
  w.PutString(tracker_.SaveState());
  w.PutString(filter_.SaveState());
  w.Put<uint64_t>(entries_.size());
  for (const PvdEntry& e : entries_) {
    w.Put(e.time_s);
    w.PutString(e.file);
  }
  internal::StateWriter last;
  if (!last_written_.vertices.empty()) internal::PutTrackedFrame(last_written_, &last);
  w.PutString(last.bytes());
  w.Put<int32_t>(anchor_frame_);
  w.PutVector(anchor_vertices_);
  WriteFileAtomically(dir_ / "tracker_state.bin", w.bytes());
}

SequenceWriter::GreyFrame SequenceWriter::ReadGrey(int frame, const FrameSet* frames) const {
  FrameSet read;
  if (frames == nullptr) {
    read = capture_->Read(frame);
    frames = &read;
  }
  GreyFrame out;
  out.frame = frame;
  for (const cv::Mat& image : frames->images) {
    cv::Mat grey;
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
    out.grey.push_back(grey);
  }
  out.masks = frames->masks;
  return out;
}

std::vector<RayConstraint> SequenceWriter::ImageTracks(int frame, const FrameSet* frames,
                                                       json* figures, ImageTrackSummary* summary) {
  if (!image_tracks_) return {};
  Timer timer;
  GreyFrame current = ReadGrey(frame, frames);
  std::vector<RayConstraint> rays;
  // Tracks start at the template's pose of frame − 1: only when that frame was tracked.
  if (!tracker_.last_vertices().empty() && last_frame_ && *last_frame_ == frame - 1) {
    if (previous_grey_.frame != frame - 1) previous_grey_ = ReadGrey(frame - 1, nullptr);
    const bool anchored = key_anchor_ && anchor_frame_ >= 0 &&
                          anchor_vertices_.size() == tracker_.last_vertices().size();
    if (anchored && key_grey_.frame != anchor_frame_) {
      key_grey_ = anchor_frame_ == frame - 1 ? previous_grey_ : ReadGrey(anchor_frame_, nullptr);
    }
    std::vector<TrackView> views;
    const Rig& rig = capture_->rig();
    for (size_t c = 0; c < rig.cameras.size(); ++c) {
      TrackView view;
      view.camera = rig.cameras[c];
      view.previous_grey = previous_grey_.grey[c];
      view.grey = current.grey[c];
      if (!previous_grey_.masks.empty()) view.previous_mask = previous_grey_.masks[c];
      if (anchored) {
        view.key_grey = key_grey_.grey[c];
        if (!key_grey_.masks.empty()) view.key_mask = key_grey_.masks[c];
      }
      views.push_back(std::move(view));
    }
    rays = TrackVertexRays(tracker_.last_vertices(), tracker_.triangles(), views, track_options_,
                           summary, anchored ? &anchor_vertices_ : nullptr);
    (*figures)["image_tracks"] = {{"candidates", summary->candidates},
                                  {"visible", summary->visible},
                                  {"rays", summary->tracked},
                                  {"anchored", summary->anchored},
                                  {"inconsistent", summary->inconsistent},
                                  {"anchor_frame", anchored ? anchor_frame_ : -1}};
  }
  previous_grey_ = std::move(current);
  (*figures)["image_track_seconds"] = timer.ElapsedSeconds();
  return rays;
}

json SequenceWriter::Process(int frame, const std::vector<DepthMap>& depths, const PolyData& mesh,
                             const FrameSet* frames) {
  json track_figures = json::object();
  ImageTrackSummary track_summary;
  const std::vector<RayConstraint> rays = ImageTracks(frame, frames, &track_figures, &track_summary);
  SurfaceSamples target;
  for (const DepthMap& d : depths) {
    SurfaceSamples s = SampleDepthMap(d, sample_options_);
    target.points.insert(target.points.end(), s.points.begin(), s.points.end());
    target.normals.insert(target.normals.end(), s.normals.begin(), s.normals.end());
  }
  // The template (built when the tracker has none) covers the first
  // reference view only unless asked otherwise: the union of several views'
  // meshes holds each hair region once per view that sees it.
  PolyData first_view;
  const bool one_view = tracker_.last_vertices().empty() && depths.size() > 1 && !template_all_views_;
  if (one_view) first_view = DepthMapToMesh(DepthMeshOptions{}, depths[0]);
  const PolyData& surface = one_view ? first_view : mesh;
  TrackedFrame tracked = tracker_.Track(frame, surface.points, surface.triangles, target, rays);
  json figures = {{"tracked", !tracked.vertices.empty()},
                  {"vertices", tracked.vertices.size()},
                  {"key_frame", tracked.key_frame},
                  {"key_frame_reason", tracked.key_frame_reason},
                  {"segment", tracked.segment},
                  {"fit_mean_residual_mm", tracked.fit.mean_residual_m * 1e3},
                  {"fit_unmatched_share", tracked.fit.unmatched_share},
                  {"fit_seconds", tracked.fit.seconds},
                  {"edge_stretch_p95", tracked.edge_stretch_p95}};
  figures.update(track_figures);
  if (!tracked.vertices.empty()) {
    // Anchor the image tracks here when there is no anchor yet, or when the
    // anchor's images no longer re-track most rays (the hair changed its look).
    if (key_anchor_ && image_tracks_ &&
        (anchor_frame_ < 0 || anchor_vertices_.size() != tracker_.last_vertices().size() ||
         (track_summary.tracked > 0 &&
          track_summary.anchored < anchor_refresh_ * track_summary.tracked))) {
      anchor_frame_ = frame;
      anchor_vertices_ = tracker_.last_vertices();
    }
    for (const TrackedFrame& ready : filter_.Push(std::move(tracked))) Emit(ready);
    if (!entries_.empty()) WritePvd(PvdPath(), entries_);
  }
  last_frame_ = frame;
  SaveState();
  return figures;
}

void SequenceWriter::Finish() {
  for (const TrackedFrame& ready : filter_.Flush()) Emit(ready);
  if (!entries_.empty()) WritePvd(PvdPath(), entries_);
  SaveState();
}

}  // namespace hair4d::apps
