#include "temporal/sequence_tracker.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

#include "core/geometry/nearest_neighbors.h"
#include "core/util/error.h"
#include "core/util/statistics.h"
#include "temporal/state_codec.h"

namespace hair4d {

void SequenceTrackerOptions::Validate() const {
  template_options.Validate();
  fit.Validate();
  auto fail = [](const std::string& field, double value, const std::string& rule) {
    throw OptionsError("SequenceTrackerOptions." + field, std::to_string(value) + " " + rule);
  };
  if (!(keyframe_max_residual_m > 0))
    fail("keyframe_max_residual_m", keyframe_max_residual_m, "must be > 0");
  if (!(keyframe_max_unmatched > 0 && keyframe_max_unmatched <= 1)) {
    fail("keyframe_max_unmatched", keyframe_max_unmatched, "must be in (0, 1]");
  }
  if (!(keyframe_unmatched_margin >= 0 && keyframe_unmatched_margin <= 1)) {
    fail("keyframe_unmatched_margin", keyframe_unmatched_margin, "must be in [0, 1]");
  }
  if (tracked_stages < 1 || tracked_stages > static_cast<int>(fit.rigid_weights.size())) {
    fail("tracked_stages", tracked_stages,
         "must be in [1, " + std::to_string(fit.rigid_weights.size()) + "] (the fit's stages)");
  }
  if (!(detail_smoothing > 0 && detail_smoothing <= 1)) {
    fail("detail_smoothing", detail_smoothing, "must be in (0, 1]");
  }
  if (!(keyframe_max_edge_stretch > 1))
    fail("keyframe_max_edge_stretch", keyframe_max_edge_stretch, "must be > 1");
  if (!(head_anchor_weight >= 0)) fail("head_anchor_weight", head_anchor_weight, "must be >= 0");
  if (!(head_anchor_gate_m > 0)) fail("head_anchor_gate_m", head_anchor_gate_m, "must be > 0");
  if (!(head_anchor_smoothing > 0 && head_anchor_smoothing <= 1)) {
    fail("head_anchor_smoothing", head_anchor_smoothing, "must be in (0, 1]");
  }
  reregister_align.Validate();
  tps_prior.Validate();
}

SequenceTracker::SequenceTracker(const SequenceTrackerOptions& options) : options_(options) {
  options_.Validate();
  tracked_fit_ = options_.fit;
  const size_t skip = options_.fit.rigid_weights.size() - options_.tracked_stages;
  tracked_fit_.rigid_weights.erase(tracked_fit_.rigid_weights.begin(),
                                   tracked_fit_.rigid_weights.begin() + skip);
  tracked_fit_.smooth_weights.erase(tracked_fit_.smooth_weights.begin(),
                                    tracked_fit_.smooth_weights.begin() + skip);
}

namespace {

double EdgeStretchP95(const std::vector<double>& rest, const std::vector<double>& now) {
  std::vector<double> ratio;
  ratio.reserve(rest.size());
  for (size_t i = 0; i < rest.size() && i < now.size(); ++i) {
    if (rest[i] > 0) ratio.push_back(std::max(now[i] / rest[i], rest[i] / std::max(now[i], 1e-12)));
  }
  if (ratio.empty()) return 1.0;
  return Quantile(ratio, 0.95, QuantileRule::kLower);
}

std::vector<Eigen::Vector3f> ToFloat(const std::vector<Eigen::Vector3d>& points) {
  std::vector<Eigen::Vector3f> out;
  out.reserve(points.size());
  for (const auto& p : points) out.push_back(p.cast<float>());
  return out;
}

}  // namespace

void SequenceTracker::SetRest(const std::vector<Eigen::Vector3d>& rest) {
  template_.vertices = rest;
  template_edges_m_ = EdgeLengths(template_.vertices, template_.triangles);
  graph_ = std::make_unique<DeformationGraph>(template_.vertices, options_.fit.graph);
  params_ = graph_->IdentityParameters();
  previous_params_.clear();
  previous_ = rest;
}

void SequenceTracker::StartFrom(const TemplateMesh& given,
                                const std::optional<Eigen::Isometry3d>& given_pose) {
  if (key_frames_ > 0) throw OptionsError("template", "given after the first tracked frame");
  if (given.vertices.empty() || given.triangles.empty()) {
    throw OptionsError("template", "has no vertices or triangles");
  }
  if (given.vertex_ids.size() != given.vertices.size()) {
    throw OptionsError("template", std::to_string(given.vertex_ids.size()) + " ids for " +
                                       std::to_string(given.vertices.size()) + " vertices");
  }
  template_ = given;
  SetRest(template_.vertices);
  rest_unmatched_share_ = 0.0;
  detail_m_.assign(template_.vertices.size(), 0.0);
  segment_ = 0;
  given_pose_ = given_pose;
}

TrackedFrame SequenceTracker::StartTemplate(
    int frame, const std::vector<Eigen::Vector3d>& surface_vertices,
    const std::vector<std::array<int, 3>>& surface_triangles) {
  TemplateMesh fresh =
      BuildTemplate(surface_vertices, surface_triangles, options_.template_options);
  if (fresh.vertices.empty()) return TrackedFrame{};
  template_ = std::move(fresh);
  SetRest(template_.vertices);
  rest_unmatched_share_ = 0.0;
  detail_m_.assign(template_.vertices.size(), 0.0);
  ++key_frames_;
  segment_ = 0;

  TrackedFrame out;
  out.frame = frame;
  out.triangles = template_.triangles;
  out.vertex_ids = template_.vertex_ids;
  out.vertices = template_.vertices;
  out.vertex_residual_m.assign(out.vertices.size(), 0.0);
  out.key_frame = true;
  out.key_frame_reason = "first frame";
  out.segment = segment_;
  return out;
}

namespace {

int MatchedCount(const std::vector<Eigen::Vector3d>& vertices, const NearestNeighbors3d& index,
                 double max_distance_m) {
  int n = 0;
  for (const auto& nn : index.Nearest(ToFloat(vertices))) {
    if (nn.index >= 0 && nn.distance_m <= max_distance_m) ++n;
  }
  return n;
}

}  // namespace

std::vector<Eigen::Vector3d> SequenceTracker::WithDetail(const NonRigidFitResult& fit) {
  std::vector<Eigen::Vector3d> out = fit.base_vertices;
  if (!options_.fit.detail_step) return out;
  const std::vector<Eigen::Vector3d> normals =
      VertexNormals(fit.base_vertices, template_.triangles);
  const double s = options_.detail_smoothing;
  for (size_t v = 0; v < out.size() && v < detail_m_.size(); ++v) {
    const double step =
        v < fit.detail_m.size() && std::isfinite(fit.detail_m[v]) ? fit.detail_m[v] : 0.0;
    detail_m_[v] += s * (step - detail_m_[v]);
    out[v] += detail_m_[v] * normals[v];
  }
  return out;
}

std::vector<AnchorConstraint> SequenceTracker::HeadAnchors(
    const std::optional<Eigen::Isometry3d>& pose) const {
  std::vector<AnchorConstraint> out;
  if (!(options_.head_anchor_weight > 0) || !pose ||
      anchor_head_points_.size() != template_.vertices.size()) {
    return out;
  }
  for (size_t v = 0; v < anchor_head_points_.size(); v += options_.fit.fit_vertex_stride) {
    if (anchor_weights_[v] > 0) {
      AnchorConstraint anchor;
      anchor.vertex = static_cast<int>(v);
      anchor.point = *pose * anchor_head_points_[v];
      anchor.weight = options_.head_anchor_weight * anchor_weights_[v];
      if (options_.head_anchor_along_surface) {
        anchor.normal = pose->linear() * anchor_head_normals_[v];
      }
      out.push_back(anchor);
    }
  }
  return out;
}

namespace {

// Median over the anchors that have viewing rays of the smallest distance of the anchor's
// target from one of its vertex's rays; NaN when none has.
double AnchorRayMedian(const std::vector<AnchorConstraint>& anchors,
                       const std::vector<RayConstraint>& rays) {
  if (anchors.empty() || rays.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::unordered_map<int, std::vector<const RayConstraint*>> by_vertex;
  for (const RayConstraint& ray : rays) by_vertex[ray.vertex].push_back(&ray);
  std::vector<double> distances;
  for (const AnchorConstraint& anchor : anchors) {
    const auto it = by_vertex.find(anchor.vertex);
    if (it == by_vertex.end()) continue;
    double best = std::numeric_limits<double>::infinity();
    for (const RayConstraint* ray : it->second) {
      const Eigen::Vector3d d = ray->direction.normalized();
      best = std::min(best, (anchor.point - ray->origin).cross(d).norm());
    }
    distances.push_back(best);
  }
  if (distances.empty()) return std::numeric_limits<double>::quiet_NaN();
  return Quantile(distances, 0.5, QuantileRule::kLower);
}

Eigen::Matrix3d ExpRotation(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  return angle > 0 ? Eigen::AngleAxisd(angle, w / angle).toRotationMatrix()
                   : Eigen::Matrix3d::Identity();
}

Eigen::Vector3d LogRotation(const Eigen::Matrix3d& r) {
  const Eigen::AngleAxisd aa(r);
  return aa.angle() * aa.axis();
}

}  // namespace

std::optional<Eigen::Isometry3d> SequenceTracker::SmoothHeadPose(
    const std::optional<HeadMotion>& head) {
  if (!(options_.head_anchor_weight > 0) || !head || !head->pose) return std::nullopt;
  if (!smoothed_pose_ || smoothed_frames_ == 1) {
    // The first pose starts the filter, the second gives its velocity.
    if (smoothed_pose_) {
      smoothed_angular_ = LogRotation(head->pose->linear() * smoothed_pose_->linear().transpose());
      smoothed_linear_ = head->pose->translation() - smoothed_pose_->translation();
    }
    smoothed_pose_ = *head->pose;
    ++smoothed_frames_;
    return smoothed_pose_;
  }
  ++smoothed_frames_;
  const double alpha = options_.head_anchor_smoothing;
  const double beta = alpha * alpha / (2 - alpha);
  const Eigen::Matrix3d predicted_r = ExpRotation(smoothed_angular_) * smoothed_pose_->linear();
  const Eigen::Vector3d predicted_t = smoothed_pose_->translation() + smoothed_linear_;
  const Eigen::Vector3d innovation_r = LogRotation(head->pose->linear() * predicted_r.transpose());
  const Eigen::Vector3d innovation_t = head->pose->translation() - predicted_t;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = ExpRotation(alpha * innovation_r) * predicted_r;
  pose.translation() = predicted_t + alpha * innovation_t;
  smoothed_angular_ += beta * innovation_r;
  smoothed_linear_ += beta * innovation_t;
  smoothed_pose_ = pose;
  return pose;
}

TrackedFrame SequenceTracker::ReRegister(int frame, const SurfaceSamples& target,
                                         const std::vector<RayConstraint>& rays,
                                         const std::vector<AnchorConstraint>& anchors,
                                         const std::string& reason,
                                         const std::vector<Eigen::Vector3d>* from) {
  // Start from the last good pose; take the rigid alignment only where it
  // brings more vertices within the fit's correspondence radius (a jump), so a
  // key-frame for a slowly growing residual does not slide the template.
  std::vector<Eigen::Vector3d> start = from != nullptr ? *from : previous_;
  const Eigen::Isometry3d motion = RigidAlign(start, target, options_.reregister_align);
  std::vector<Eigen::Vector3d> moved(start.size());
  for (size_t i = 0; i < start.size(); ++i) moved[i] = motion * start[i];
  {
    const NearestNeighbors3d index(ToFloat(target.points));
    if (MatchedCount(moved, index, options_.fit.max_distance_m) >
        MatchedCount(start, index, options_.fit.max_distance_m)) {
      start = std::move(moved);
    }
  }
  const NonRigidFitResult fit =
      FitNonRigid(start, template_.triangles, target, options_.fit, rays, anchors);
  SetRest(fit.base_vertices);
  rest_unmatched_share_ = fit.summary.unmatched_share;
  ++key_frames_;

  TrackedFrame out;
  out.frame = frame;
  out.vertices = WithDetail(fit);
  out.triangles = template_.triangles;
  out.vertex_ids = template_.vertex_ids;
  out.vertex_residual_m = fit.vertex_residual_m;
  out.key_frame = true;
  out.key_frame_reason = reason;
  out.segment = segment_;
  out.fit = fit.summary;
  return out;
}

void SequenceTracker::SetUpHeadAnchor(const std::vector<Eigen::Vector3d>& vertices,
                                      const Eigen::Isometry3d& pose, const Eigen::Vector3d& up) {
  const Eigen::Isometry3d head_from_world = pose.inverse();
  anchor_head_points_.clear();
  anchor_head_points_.reserve(vertices.size());
  for (const Eigen::Vector3d& v : vertices) anchor_head_points_.push_back(head_from_world * v);
  anchor_head_normals_ = VertexNormals(vertices, template_.triangles);
  for (Eigen::Vector3d& n : anchor_head_normals_) n = head_from_world.linear() * n;
  anchor_weights_ = HeightWeights(vertices, up);
}

TrackedFrame SequenceTracker::Track(int frame, const std::vector<Eigen::Vector3d>& surface_vertices,
                                    const std::vector<std::array<int, 3>>& surface_triangles,
                                    const SurfaceSamples& target,
                                    const std::vector<RayConstraint>& rays,
                                    const std::optional<HeadMotion>& head) {
  const std::optional<Eigen::Isometry3d> anchor_pose = SmoothHeadPose(head);
  // A given template with its frame's head pose: the anchor comes from the template there.
  if (key_frames_ == 0 && given_pose_ && anchor_pose && anchor_head_points_.empty() &&
      !template_.vertices.empty()) {
    SetUpHeadAnchor(template_.vertices, *given_pose_, head->up);
  }
  TrackedFrame out =
      TrackOnce(frame, surface_vertices, surface_triangles, target, rays, head, anchor_pose);
  // Otherwise the head anchor is set up at the first tracked frame with a pose: the hair's
  // smooth vertices there, in the head frame.
  if (!out.vertices.empty() && anchor_pose && anchor_head_points_.empty()) {
    SetUpHeadAnchor(previous_, *anchor_pose, head->up);
  }
  if (!out.vertices.empty()) given_pose_.reset();
  return out;
}

TrackedFrame SequenceTracker::TrackOnce(int frame,
                                        const std::vector<Eigen::Vector3d>& surface_vertices,
                                        const std::vector<std::array<int, 3>>& surface_triangles,
                                        const SurfaceSamples& target,
                                        const std::vector<RayConstraint>& rays,
                                        const std::optional<HeadMotion>& head,
                                        const std::optional<Eigen::Isometry3d>& anchor_pose) {
  if (surface_triangles.empty() || target.points.empty()) return TrackedFrame{};
  if (template_.vertices.empty()) return StartTemplate(frame, surface_vertices, surface_triangles);
  // A given template with its frame's head pose starts where the head's motion since then
  // takes it. Its image tracks span all the frames in between, and those that end far from
  // where the head put their vertex have locked onto look-alike hair: they are left out.
  std::vector<Eigen::Vector3d> head_start;
  std::vector<RayConstraint> kept_rays;
  const std::vector<RayConstraint>* used_rays = &rays;
  if (key_frames_ == 0 && given_pose_ && anchor_pose) {
    const Eigen::Isometry3d motion = *anchor_pose * given_pose_->inverse();
    head_start.resize(previous_.size());
    for (size_t i = 0; i < head_start.size(); ++i) head_start[i] = motion * previous_[i];
    for (const RayConstraint& ray : rays) {
      const Eigen::Vector3d d = ray.direction.normalized();
      if ((head_start[ray.vertex] - ray.origin).cross(d).norm() <= options_.head_anchor_gate_m) {
        kept_rays.push_back(ray);
      }
    }
    used_rays = &kept_rays;
  }
  std::vector<AnchorConstraint> anchors = HeadAnchors(anchor_pose);
  const double ray_median_m = AnchorRayMedian(anchors, *used_rays);
  const bool gated = ray_median_m > options_.head_anchor_gate_m;
  if (gated) anchors.clear();
  auto with_gate = [&](TrackedFrame tracked) {
    tracked.head_anchor_ray_median_m = ray_median_m;
    tracked.head_anchor_gated = gated;
    return tracked;
  };
  if (key_frames_ == 0) {
    if (!head_start.empty()) {
      TrackedFrame out =
          with_gate(ReRegister(frame, target, kept_rays, anchors,
                               "given template registered from the head pose", &head_start));
      out.given_rays_dropped = static_cast<int>(rays.size() - kept_rays.size());
      return out;
    }
    return with_gate(ReRegister(frame, target, rays, anchors, "given template registered"));
  }
  std::vector<NodeParameters> initial = params_;
  if (options_.constant_velocity && previous_params_.size() == params_.size()) {
    for (size_t j = 0; j < initial.size(); ++j) {
      for (int k = 0; k < 12; ++k) initial[j][k] += params_[j][k] - previous_params_[j][k];
    }
  }
  if (options_.head_prior && head) initial = HeadMotionPrior(*graph_, params_, initial, *head);
  TpsPriorSummary prior;
  initial = TpsMotionPrior(*graph_, initial, rays, options_.tps_prior, &prior);
  NonRigidFitResult fit = FitGraph(*graph_, template_.triangles, target, tracked_fit_,
                                   std::move(initial), rays, anchors);
  // Quality and the state use the smooth graph deformation: the per-vertex
  // detail step is output only, so its noise does not accumulate over frames.
  const double stretch =
      EdgeStretchP95(template_edges_m_, EdgeLengths(fit.base_vertices, template_.triangles));

  std::string reason;
  if (fit.summary.mean_residual_m > options_.keyframe_max_residual_m) {
    reason = "fit residual " + std::to_string(fit.summary.mean_residual_m * 1e3) + " mm";
  } else if (fit.summary.unmatched_share >
             std::max(options_.keyframe_max_unmatched,
                      rest_unmatched_share_ + options_.keyframe_unmatched_margin)) {
    reason = "unmatched share " + std::to_string(fit.summary.unmatched_share);
  } else if (stretch > options_.keyframe_max_edge_stretch) {
    reason = "edge stretch " + std::to_string(stretch);
  }
  if (!reason.empty()) return with_gate(ReRegister(frame, target, rays, anchors, reason));

  TrackedFrame out;
  out.frame = frame;
  out.vertices = WithDetail(fit);
  out.triangles = template_.triangles;
  out.vertex_ids = template_.vertex_ids;
  out.vertex_residual_m = fit.vertex_residual_m;
  out.segment = segment_;
  out.fit = fit.summary;
  out.edge_stretch_p95 = stretch;
  out.tps_prior = prior;
  out.head_anchor_ray_median_m = ray_median_m;
  out.head_anchor_gated = gated;
  previous_params_ = std::move(params_);
  params_ = std::move(fit.parameters);
  previous_ = fit.base_vertices;
  return out;
}

namespace internal {

void PutTrackedFrame(const TrackedFrame& f, StateWriter* w) {
  w->Put<int32_t>(f.frame);
  w->PutVector(f.vertices);
  w->PutVector(f.triangles);
  w->PutVector(f.vertex_ids);
  w->PutVector(f.vertex_residual_m);
  w->Put<uint8_t>(f.key_frame ? 1 : 0);
  w->Put<int32_t>(f.segment);
  w->PutString(f.key_frame_reason);
  // Field by field: the struct's padding bytes are undefined, and its wall-clock seconds
  // would make two runs' states differ; a restored frame's fit.seconds is 0.
  w->Put<double>(f.fit.mean_residual_m);
  w->Put<double>(f.fit.unmatched_share);
  w->Put<int32_t>(f.fit.num_nodes);
  w->Put<int32_t>(f.fit.solver_iterations);
  w->Put<int32_t>(f.fit.rays);
  w->Put(f.edge_stretch_p95);
}

TrackedFrame GetTrackedFrame(StateReader* r) {
  TrackedFrame f;
  f.frame = r->Get<int32_t>();
  f.vertices = r->GetPoints();
  f.triangles = r->GetVector<std::array<int, 3>>();
  f.vertex_ids = r->GetVector<int>();
  f.vertex_residual_m = r->GetVector<double>();
  f.key_frame = r->Get<uint8_t>() != 0;
  f.segment = r->Get<int32_t>();
  f.key_frame_reason = r->GetString();
  f.fit.mean_residual_m = r->Get<double>();
  f.fit.unmatched_share = r->Get<double>();
  f.fit.num_nodes = r->Get<int32_t>();
  f.fit.solver_iterations = r->Get<int32_t>();
  f.fit.rays = r->Get<int32_t>();
  f.edge_stretch_p95 = r->Get<double>();
  return f;
}

}  // namespace internal

void SequenceTracker::SaveState(internal::StateWriter* writer) const {
  internal::StateWriter& w = *writer;
  w.PutVector(template_.vertices);
  w.PutVector(template_.triangles);
  w.PutVector(template_.vertex_ids);
  w.PutVector(params_);
  w.PutVector(previous_params_);
  w.PutVector(previous_);
  w.Put<int32_t>(key_frames_);
  w.Put<int32_t>(segment_);
  w.Put<double>(rest_unmatched_share_);
  w.PutVector(detail_m_);
  w.PutVector(anchor_head_points_);
  w.PutVector(anchor_head_normals_);
  w.PutVector(anchor_weights_);
  w.Put<int32_t>(smoothed_frames_);
  w.Put<uint8_t>(smoothed_pose_ ? 1 : 0);
  if (smoothed_pose_) {
    for (int k = 0; k < 16; ++k) w.Put(smoothed_pose_->matrix().data()[k]);
  }
  for (int k = 0; k < 3; ++k) w.Put(smoothed_angular_[k]);
  for (int k = 0; k < 3; ++k) w.Put(smoothed_linear_[k]);
}

void SequenceTracker::LoadState(internal::StateReader* reader) {
  internal::StateReader& r = *reader;
  template_.vertices = r.GetPoints();
  template_.triangles = r.GetVector<std::array<int, 3>>();
  template_.vertex_ids = r.GetVector<int>();
  std::vector<NodeParameters> params = r.GetVector<NodeParameters>();
  std::vector<NodeParameters> previous_params = r.GetVector<NodeParameters>();
  std::vector<Eigen::Vector3d> previous = r.GetPoints();
  key_frames_ = r.Get<int32_t>();
  segment_ = r.Get<int32_t>();
  rest_unmatched_share_ = r.Get<double>();
  std::vector<double> detail = r.GetVector<double>();
  std::vector<Eigen::Vector3d> anchor_points = r.GetPoints();
  std::vector<Eigen::Vector3d> anchor_normals = r.GetPoints();
  std::vector<double> anchor_weights = r.GetVector<double>();
  const int smoothed_frames = r.Get<int32_t>();
  std::optional<Eigen::Isometry3d> smoothed_pose;
  if (r.Get<uint8_t>() != 0) {
    Eigen::Matrix4d m;
    for (int k = 0; k < 16; ++k) m.data()[k] = r.Get<double>();
    smoothed_pose = Eigen::Isometry3d(m);
  }
  Eigen::Vector3d smoothed_angular, smoothed_linear;
  for (int k = 0; k < 3; ++k) smoothed_angular[k] = r.Get<double>();
  for (int k = 0; k < 3; ++k) smoothed_linear[k] = r.Get<double>();
  if (anchor_weights.size() != anchor_points.size() ||
      anchor_normals.size() != anchor_points.size() ||
      (!anchor_points.empty() && anchor_points.size() != template_.vertices.size())) {
    throw FormatError(r.source(), "tracking state's head anchor does not match its template");
  }
  graph_.reset();
  if (!template_.vertices.empty()) {
    SetRest(template_.vertices);  // the graph is a deterministic function of the rest shape
    if (params.size() != params_.size() ||
        (!previous_params.empty() && previous_params.size() != params_.size()) ||
        previous.size() != template_.vertices.size() ||
        detail.size() != template_.vertices.size()) {
      throw FormatError(r.source(), "tracking state does not match its template");
    }
  }
  params_ = std::move(params);
  previous_params_ = std::move(previous_params);
  previous_ = std::move(previous);
  detail_m_ = std::move(detail);
  anchor_head_points_ = std::move(anchor_points);
  anchor_head_normals_ = std::move(anchor_normals);
  anchor_weights_ = std::move(anchor_weights);
  smoothed_frames_ = smoothed_frames;
  smoothed_pose_ = smoothed_pose;
  smoothed_angular_ = smoothed_angular;
  smoothed_linear_ = smoothed_linear;
}

}  // namespace hair4d
