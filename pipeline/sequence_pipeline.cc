#include "pipeline/sequence_pipeline.h"

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "core/mesh/depth_mesh.h"
#include "core/util/error.h"
#include "core/util/timer.h"
#include "temporal/state_codec.h"

namespace hair4d {
using nlohmann::json;

namespace {

// The resume state: "H4SQ", then a version. Older hair4d wrote "WS4H" and "WS4I" states
// around separate tracker and filter states.
constexpr uint32_t kStateMagic = 0x51533448;
constexpr uint32_t kStateVersion = 3;
constexpr uint32_t kOlderStateMagics[] = {0x48345357, 0x49345357};
constexpr double kConfidenceResidual_m = 0.001;  // confidence = exp(-residual / this)

}  // namespace

SequencePipeline::SequencePipeline(const TrackOptions& options, const Rig& rig,
                                   FrameReader read_frame)
    : options_(options),
      rig_(rig),
      read_frame_(std::move(read_frame)),
      image_tracks_(options.image_tracks && read_frame_ != nullptr),
      tracker_(options.tracker),
      filter_(options.filter) {
  options_.Validate();
  if (options_.head_pose && read_frame_ != nullptr) head_.emplace(options_.head, rig_.cameras);
}

int SequencePipeline::key_frames() const { return tracker_.key_frames(); }

SequencePipeline::GreyFrame SequencePipeline::Grey(int frame, const FrameSet* frames) const {
  FrameSet read;
  if (frames == nullptr) {
    read = read_frame_(frame);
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

std::vector<RayConstraint> SequencePipeline::ImageTracks(int frame, const FrameSet* frames,
                                                         json* figures,
                                                         ImageTrackSummary* summary) {
  if (!image_tracks_) return {};
  Timer timer;
  GreyFrame current = Grey(frame, frames);
  std::vector<RayConstraint> rays;
  // Tracks start at the template's pose of frame − 1: only when that frame was tracked; or,
  // for a given template not registered yet, at its pose of the frame it was built on.
  const bool from_given = given_frame_ >= 0 && !registered() && given_frame_ != frame;
  const int from = from_given ? given_frame_ : frame - 1;
  if (!tracker_.last_vertices().empty() &&
      (from_given || (last_frame_ && *last_frame_ == frame - 1))) {
    if (previous_grey_.frame != from) previous_grey_ = Grey(from, nullptr);
    const bool anchored = options_.key_anchor && anchor_frame_ >= 0 &&
                          anchor_vertices_.size() == tracker_.last_vertices().size();
    if (anchored && anchor_grey_.frame != anchor_frame_) {
      anchor_grey_ = anchor_frame_ == from ? previous_grey_ : Grey(anchor_frame_, nullptr);
    }
    std::vector<TrackView> views;
    for (size_t c = 0; c < rig_.cameras.size(); ++c) {
      TrackView view;
      view.camera = rig_.cameras[c];
      view.previous_grey = previous_grey_.grey[c];
      view.grey = current.grey[c];
      if (!previous_grey_.masks.empty()) view.previous_mask = previous_grey_.masks[c];
      if (anchored) {
        view.key_grey = anchor_grey_.grey[c];
        if (!anchor_grey_.masks.empty()) view.key_mask = anchor_grey_.masks[c];
      }
      views.push_back(std::move(view));
    }
    rays = TrackVertexRays(tracker_.last_vertices(), tracker_.triangles(), views, options_.tracks,
                           summary, anchored ? &anchor_vertices_ : nullptr);
    (*figures)["image_tracks"] = {{"candidates", summary->candidates},
                                  {"visible", summary->visible},
                                  {"rays", summary->tracked},
                                  {"anchored", summary->anchored},
                                  {"inconsistent", summary->inconsistent},
                                  {"coarse_noise_grey", summary->max_noise_grey},
                                  {"window_px", summary->max_window_px},
                                  {"anchor_frame", anchored ? anchor_frame_ : -1}};
  }
  previous_grey_ = std::move(current);
  (*figures)["image_track_seconds"] = timer.ElapsedSeconds();
  return rays;
}

SequenceFrame SequencePipeline::Release(const TrackedFrame& frame) {
  SequenceFrame out;
  out.frame = frame.frame;
  PolyData& data = out.mesh;
  data.points = frame.vertices;
  data.triangles = frame.triangles;
  const std::vector<Eigen::Vector3d> normals = VertexNormals(frame.vertices, frame.triangles);
  PointArray ids{"vertex_id", 1, PointArray::Type::kInt32, {}};
  PointArray normal{"normal", 3, PointArray::Type::kFloat32, {}};
  PointArray confidence{"confidence", 1, PointArray::Type::kFloat32, {}};
  PointArray velocity{"velocity", 3, PointArray::Type::kFloat32, {}};
  const TrackedFrame& last = last_released_;
  const bool same_topology = !last.vertices.empty() && last.segment == frame.segment &&
                             last.frame == frame.frame - 1 &&
                             last.vertices.size() == frame.vertices.size();
  const double rate_hz = rig_.frame_rate_hz;
  for (size_t v = 0; v < frame.vertices.size(); ++v) {
    ids.values.push_back(frame.vertex_ids[v]);
    for (int c = 0; c < 3; ++c) normal.values.push_back(normals[v][c]);
    const double r = v < frame.vertex_residual_m.size() ? frame.vertex_residual_m[v] : NAN;
    confidence.values.push_back(std::isfinite(r) ? std::exp(-r / kConfidenceResidual_m) : 0.0);
    const Eigen::Vector3d vel =
        same_topology ? Eigen::Vector3d((frame.vertices[v] - last.vertices[v]) * rate_hz)
                      : Eigen::Vector3d::Zero();
    for (int c = 0; c < 3; ++c) velocity.values.push_back(vel[c]);
  }
  data.point_arrays = {ids, normal, confidence, velocity};
  data.field_values = {{"frame", frame.frame},
                       {"time_s", frame.frame / rate_hz},
                       {"key_frame", frame.key_frame ? 1.0 : 0.0},
                       {"segment", frame.segment}};
  released_.push_back(frame.frame);
  last_released_ = frame;
  return out;
}

void SequencePipeline::StartFrom(const TemplateMesh& given, int given_frame) {
  // With the caller's head poses (a take's head pass), the template's frame has one of the
  // same track as this run's frames.
  std::optional<Eigen::Isometry3d> given_pose;
  if (!head_ && head_poses_) given_pose = head_poses_(given_frame);
  tracker_.StartFrom(given, given_pose);
  given_frame_ = given_frame;
  anchor_frame_ = given_frame;
  anchor_vertices_ = given.vertices;
}

PolyData SequencePipeline::TemplateSurface(const std::vector<DepthMap>& depths,
                                           const PolyData& mesh) const {
  if (depths.size() > 1 && !options_.template_all_views) {
    return DepthMapToMesh(DepthMeshOptions{}, OuterLayer(depths[0]));
  }
  return mesh;
}

TemplateMesh SequencePipeline::BuildTemplateFor(const std::vector<DepthMap>& depths,
                                                const PolyData& mesh) const {
  const PolyData surface = TemplateSurface(depths, mesh);
  return BuildTemplate(surface.points, surface.triangles, options_.tracker.template_options);
}

SequencePipeline::Step SequencePipeline::Process(int frame, const std::vector<DepthMap>& all_layers,
                                                 const PolyData& mesh, const FrameSet* frames) {
  Step step;
  // The outer layer of the hair (what the depth maps do not mark hidden): a vertex on a
  // deeper layer that the views see through gaps follows the image motion of the hair in
  // front of it (docs/notes/2026-12-25-displacement-tail.md).
  std::vector<DepthMap> depths;
  for (const DepthMap& d : all_layers) depths.push_back(OuterLayer(d));
  json track_figures = json::object();
  ImageTrackSummary track_summary;
  const std::vector<RayConstraint> rays =
      ImageTracks(frame, frames, &track_figures, &track_summary);
  SurfaceSamples target;
  for (const DepthMap& d : depths) {
    SurfaceSamples s = SampleDepthMap(d, options_.samples);
    target.points.insert(target.points.end(), s.points.begin(), s.points.end());
    target.normals.insert(target.normals.end(), s.normals.begin(), s.normals.end());
  }
  PolyData surface;  // only the first frame builds a template from it
  if (tracker_.last_vertices().empty()) surface = TemplateSurface(depths, mesh);
  const PolyData& from = tracker_.last_vertices().empty() ? surface : mesh;
  // The head pose first (the tracker's prior may use it): from this run's head tracker, or
  // from the poses the caller gave.
  std::optional<Eigen::Isometry3d> now, before;
  if (head_) {
    const Timer head_timer;
    const GreyFrame grey = Grey(frame, frames);
    HeadFrame input;
    input.frame = frame;
    input.grey = grey.grey;
    input.masks = grey.masks;
    input.depths = &depths;
    step.head = head_->Track(input);
    now = step.head->pose;
    if (last_frame_ && *last_frame_ == frame - 1) before = last_head_pose_;
    last_head_pose_ = now;
    step.figures["head"] = {{"pose", now.has_value()},
                            {"ess", step.head->ess_share},
                            {"confidence", step.head->confidence},
                            {"views_used", step.head->views_used},
                            {"views_empty", step.head->views_empty},
                            {"seconds", head_timer.ElapsedSeconds()}};
    if (std::isfinite(step.head->fill_share)) {
      step.figures["head"]["fill_share"] = step.head->fill_share;
      step.figures["head"]["sphere_centre"] = step.head->sphere_centre;
    }
  } else if (head_poses_) {
    now = head_poses_(frame);
    if (last_frame_) before = head_poses_(*last_frame_);
  }
  std::optional<HeadMotion> head;
  if ((options_.tracker.head_prior || options_.tracker.head_anchor_weight > 0) && now) {
    head.emplace();
    head->pose = now;
    if (before) head->motion = *now * before->inverse();
    head->up = Eigen::Vector3d::Zero();
    for (const Camera& camera : rig_.cameras) head->up -= camera.R.row(1).transpose();
    head->up = head->up.norm() > 0 ? head->up.normalized() : Eigen::Vector3d::UnitY();
  }
  TrackedFrame tracked = tracker_.Track(frame, from.points, from.triangles, target, rays, head);
  step.figures.update({{"tracked", !tracked.vertices.empty()},
                       {"vertices", tracked.vertices.size()},
                       {"key_frame", tracked.key_frame},
                       {"key_frame_reason", tracked.key_frame_reason},
                       {"segment", tracked.segment},
                       {"fit_mean_residual_mm", tracked.fit.mean_residual_m * 1e3},
                       {"fit_unmatched_share", tracked.fit.unmatched_share},
                       {"fit_seconds", tracked.fit.seconds},
                       {"edge_stretch_p95", tracked.edge_stretch_p95}});
  if (options_.tracker.tps_prior.enabled) {
    step.figures.update(
        {{"tps_applied", tracked.tps_prior.applied},
         {"tps_correspondences", tracked.tps_prior.correspondences},
         {"tps_control_points", tracked.tps_prior.control_points},
         {"tps_nodes_moved", tracked.tps_prior.nodes_moved},
         {"tps_median_displacement_mm", tracked.tps_prior.median_displacement_m * 1e3},
         {"tps_seconds", tracked.tps_prior.seconds}});
  }
  step.figures.update(track_figures);
  if (options_.tracker.head_prior) step.figures["head_prior"] = head && head->motion;
  if (tracked.given_rays_dropped >= 0) {
    step.figures["given_rays_dropped"] = tracked.given_rays_dropped;
  }
  if (options_.tracker.head_anchor_weight > 0) {
    step.figures["head_anchors"] = tracked.fit.anchors;
    step.figures["head_anchor_gated"] = tracked.head_anchor_gated;
    if (std::isfinite(tracked.head_anchor_ray_median_m)) {
      step.figures["head_anchor_ray_median_mm"] = tracked.head_anchor_ray_median_m * 1e3;
    }
  }
  if (!tracked.vertices.empty()) {
    // Anchor the image tracks here when there is no anchor yet, or when the anchor's
    // images no longer re-track most rays (the hair changed its look).
    if (options_.key_anchor && image_tracks_ &&
        (anchor_frame_ < 0 || anchor_vertices_.size() != tracker_.last_vertices().size() ||
         (track_summary.tracked > 0 &&
          track_summary.anchored < options_.anchor_refresh * track_summary.tracked))) {
      anchor_frame_ = frame;
      anchor_vertices_ = tracker_.last_vertices();
    }
    for (const TrackedFrame& ready : filter_.Push(std::move(tracked))) {
      step.released.push_back(Release(ready));
    }
  }
  last_frame_ = frame;
  return step;
}

std::vector<SequenceFrame> SequencePipeline::Finish() {
  std::vector<SequenceFrame> released;
  for (const TrackedFrame& ready : filter_.Flush()) released.push_back(Release(ready));
  return released;
}

std::string SequencePipeline::SaveState() const {
  internal::StateWriter w;
  w.Put(kStateMagic);
  w.Put(kStateVersion);
  w.Put<int32_t>(last_frame_.value_or(-1));
  tracker_.SaveState(&w);
  filter_.SaveState(&w);
  w.PutVector(released_);
  w.Put<uint8_t>(last_released_.vertices.empty() ? 0 : 1);
  if (!last_released_.vertices.empty()) internal::PutTrackedFrame(last_released_, &w);
  w.Put<int32_t>(anchor_frame_);
  w.PutVector(anchor_vertices_);
  w.Put<uint8_t>(head_ ? 1 : 0);
  if (head_) {
    w.PutString(head_->SaveState());
    w.Put<uint8_t>(last_head_pose_ ? 1 : 0);
    if (last_head_pose_) {
      for (int k = 0; k < 16; ++k) w.Put(last_head_pose_->matrix().data()[k]);
    }
  }
  return w.bytes();
}

void SequencePipeline::LoadState(const std::string& bytes, const std::string& source) {
  internal::StateReader r(bytes, source);
  const uint32_t magic = r.Get<uint32_t>();
  for (uint32_t older : kOlderStateMagics) {
    if (magic == older) {
      throw FormatError(source,
                        "tracking state of an older hair4d; delete the sequence/ folder "
                        "to track afresh");
    }
  }
  if (magic != kStateMagic) {
    throw FormatError(source, "not a hair4d tracking state; delete it to start afresh");
  }
  const uint32_t version = r.Get<uint32_t>();
  if (version != kStateVersion) {
    throw FormatError(source, "tracking state of format " + std::to_string(version) +
                                  ", this hair4d reads " + std::to_string(kStateVersion) +
                                  "; delete the sequence/ folder to track afresh");
  }
  const int32_t last = r.Get<int32_t>();
  last_frame_ = last >= 0 ? std::optional<int>(last) : std::nullopt;
  tracker_.LoadState(&r);
  filter_.LoadState(&r);
  released_ = r.GetVector<int>();
  last_released_ = TrackedFrame();
  if (r.Get<uint8_t>() != 0) last_released_ = internal::GetTrackedFrame(&r);
  anchor_frame_ = r.Get<int32_t>();
  anchor_vertices_ = r.GetPoints();
  const bool with_head = r.Get<uint8_t>() != 0;
  if (with_head != head_.has_value()) {
    throw FormatError(source, std::string("tracking state ") + (with_head ? "with" : "without") +
                                  " a head pose, for a run the other way; delete the sequence/ "
                                  "folder to track afresh");
  }
  last_head_pose_.reset();
  if (head_) {
    head_->LoadState(r.GetString(), source);
    if (r.Get<uint8_t>() != 0) {
      Eigen::Matrix4d m;
      for (int k = 0; k < 16; ++k) m.data()[k] = r.Get<double>();
      last_head_pose_ = Eigen::Isometry3d(m);
    }
  }
}

}  // namespace hair4d
