// Frame-to-frame tracking of one template through a sequence (ALGORITHM.md
// §8.2–8.3). The first frame's surface becomes the template, and its
// deformation graph is built once on it: every later frame starts from a
// constant-velocity extrapolation of the node parameters of the previous two
// frames and is fitted to the frame's depth samples (temporal/nonrigid_fit.h
// FitGraph), so the stiffness terms hold the template's own shape rather than
// the last frame's (no accumulation of per-frame stretch). Topology never
// changes: every output frame has the template's vertices, triangles and ids,
// so vertex i is the same piece of hair throughout the sequence.
//
// Drift control: when the fit residual, the share of vertices without a
// correspondence, or the mesh quality (edge stretch against the template's
// rest edges) crosses its bound, the frame becomes a key-frame (the unmatched
// bound sits at least a margin above the share the last key-frame reached). The template
// is re-registered, not rebuilt: the last good pose is aligned rigidly to the
// frame (trimmed ICP, kept only when it matches more vertices) and fitted with
// a fresh graph, and that fit becomes the new rest shape (rest edges, graph).
// Vertex count, triangles and ids are carried unchanged; key-frames are marked
// in the output and the segment number stays the same. Metres; compute only.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "temporal/motion_prior.h"
#include "temporal/nonrigid_fit.h"
#include "temporal/template_mesh.h"

namespace hair4d {

struct SequenceTrackerOptions {
  TemplateOptions template_options;
  NonRigidFitOptions fit;
  double keyframe_max_residual_m = 0.002;  // mean fit residual bound, metres; > 0
  double keyframe_max_unmatched = 0.35;    // share of unmatched vertices bound; (0, 1]
  // ... raised to (the share the last key-frame's fit reached + this), so that
  // a template that a re-registration cannot bring under the bound (depth maps
  // covering less of the hair than the template) is not re-registered at
  // every frame; [0, 1].
  double keyframe_unmatched_margin = 0.1;
  double keyframe_max_edge_stretch = 2.0;  // p95 of edge length / template edge length; > 1
  RigidAlignOptions reregister_align;      // rigid pre-alignment at a key-frame
  bool constant_velocity = true;           // predict from the last two frames
  // Stiffness stages of `fit` a frame tracked from the prediction uses: the last n (a
  // key-frame's fresh fit uses them all); [1, stages of `fit`]; docs/DEFAULTS.md.
  int tracked_stages = 2;
  // The per-vertex detail step (NonRigidFitOptions::detail_step) reaches the output
  // through a running offset along the normal, d ← d + s·(step − d), step = 0 where the
  // frame took none: s, the share of a frame's own step; (0, 1]; docs/DEFAULTS.md.
  double detail_smoothing = 0.1;
  // A tracked frame's initial guess moved by a thin-plate spline through its triangulated
  // image tracks (temporal/motion_prior.h); not at key-frames.
  TpsPriorOptions tps_prior;
  // The head's motion since the last frame (when the caller gives it) moves the prediction,
  // toward the upper hair (HeadMotionPrior); not at key-frames.
  bool head_prior = false;
  // Pull of the upper hair toward where the head's rigid motion since the frame the pull was
  // set up (the template's, when a pose is known there) puts it: the weight of each anchored
  // vertex (every fit.fit_vertex_stride-th, scaled by HeightWeights), residual in metres,
  // Huber scale fit.anchor_loss_m; in every fit, key-frames' too; >= 0, 0 = off.
  double head_anchor_weight = 1.0;
  // The head anchor pulls along the surface only (across the vertex's normal at the set-up,
  // moved by the head), leaving the depth to the depth samples.
  bool head_anchor_along_surface = true;
  // The anchor follows the head pose through a constant-velocity (alpha-beta) filter, which
  // takes this share of each frame's innovation (beta = alpha^2 / (2 - alpha)): the particle
  // filter's frame-to-frame noise is several times the head's; (0, 1], 1 = the raw poses.
  double head_anchor_smoothing = 0.5;
  // The anchor is left out of a frame whose anchored vertices' image tracks disagree with it:
  // the median distance of their targets from their viewing rays above this, metres (a lost
  // head pose); > 0. A given template registered from the head pose drops the image tracks
  // that end farther than this from where the head put their vertex.
  double head_anchor_gate_m = 0.008;

  // Throws OptionsError naming the field, value and rule.
  void Validate() const;
};

struct TrackedFrame {
  int frame = 0;
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<int, 3>> triangles;
  std::vector<int> vertex_ids;
  // The fit's point-to-plane residual of each vertex, measured after that frame's own
  // detail step (the output carries the running offset instead, see
  // detail_smoothing); NaN where unmatched.
  std::vector<double> vertex_residual_m;
  bool key_frame = false;        // the template was built (first frame) or re-registered here
  int segment = 0;               // number of the template: topology is constant within a segment
                                 // (one template per tracker, so 0 for every frame)
  std::string key_frame_reason;  // empty, "first frame", or the bound that was crossed
  NonRigidFitSummary fit;
  double edge_stretch_p95 = 1.0;
  TpsPriorSummary tps_prior;  // the motion prior of a tracked frame (not kept in the state)
  // The head anchor's targets: median distance from their vertices' viewing rays, metres (NaN
  // without anchors or rays), and whether the gate left them out (not kept in the state).
  double head_anchor_ray_median_m = std::numeric_limits<double>::quiet_NaN();
  bool head_anchor_gated = false;
  // A given template registered from the head pose: its image tracks left out for ending
  // farther than head_anchor_gate_m from where the head put their vertex; -1 for any other
  // frame (not in the state).
  int given_rays_dropped = -1;
};

// Serialisation of one tracked frame (used by the tracker and filter states).
namespace internal {
class StateWriter;
class StateReader;
void PutTrackedFrame(const TrackedFrame& frame, StateWriter* writer);
TrackedFrame GetTrackedFrame(StateReader* reader);
}  // namespace internal

class SequenceTracker {
 public:
  explicit SequenceTracker(const SequenceTrackerOptions& options);

  // Tracks `given` (a template built on another run's frame, e.g. by `hair4d template`)
  // instead of building one from the first frame: the first Track() registers it there as a
  // key-frame does (rigid alignment, then a fresh non-rigid fit). Its vertex count, triangles
  // and ids are kept, so runs over different frame ranges share them. Before the first frame
  // only; throws OptionsError for an empty template or one whose ids do not match its vertices.
  // `given_pose` (optional): the head pose (world_from_head) at the template's frame, from the
  // same head track as the poses Track() will get. Then the head anchor is set up from the
  // template there, and the registration starts from the template moved by the head's motion
  // since that frame (so a chunk of a take starts where the head went, not only on the
  // surface).
  void StartFrom(const TemplateMesh& given,
                 const std::optional<Eigen::Isometry3d>& given_pose = std::nullopt);

  // Processes the next frame: `surface_*` is its per-frame mesh (templates are
  // built from it), `target` its oriented samples, `rays` (optional) image
  // tracks of last_vertices() into this frame (temporal/image_tracks.h). A
  // frame with no surface returns an empty TrackedFrame and leaves the state
  // unchanged.
  // `head` (optional): the head's motion since the last frame, which moves the prediction
  // (HeadMotionPrior) when options.head_prior is on, and its pose, which anchors the upper
  // hair when options.head_anchor_weight is above 0.
  TrackedFrame Track(int frame, const std::vector<Eigen::Vector3d>& surface_vertices,
                     const std::vector<std::array<int, 3>>& surface_triangles,
                     const SurfaceSamples& target, const std::vector<RayConstraint>& rays = {},
                     const std::optional<HeadMotion>& head = std::nullopt);

  // The template's smooth (graph-only) vertices at the last tracked frame, in
  // template vertex order; empty before the first frame. Image tracks start here.
  const std::vector<Eigen::Vector3d>& last_vertices() const { return previous_; }
  const std::vector<std::array<int, 3>>& triangles() const { return template_.triangles; }

  int key_frames() const { return key_frames_; }

  // The whole state after the last Track() call, and its restoration, so that a killed
  // run resumes with the same results; part of the sequence's one versioned resume state
  // (pipeline/sequence_pipeline.h). LoadState throws FormatError on corrupt input.
  void SaveState(internal::StateWriter* writer) const;
  void LoadState(internal::StateReader* reader);

 private:
  TrackedFrame StartTemplate(int frame, const std::vector<Eigen::Vector3d>& surface_vertices,
                             const std::vector<std::array<int, 3>>& surface_triangles);
  TrackedFrame TrackOnce(int frame, const std::vector<Eigen::Vector3d>& surface_vertices,
                         const std::vector<std::array<int, 3>>& surface_triangles,
                         const SurfaceSamples& target, const std::vector<RayConstraint>& rays,
                         const std::optional<HeadMotion>& head,
                         const std::optional<Eigen::Isometry3d>& anchor_pose);
  // `start` (optional): where the fit starts instead of the last frame's vertices.
  TrackedFrame ReRegister(int frame, const SurfaceSamples& target,
                          const std::vector<RayConstraint>& rays,
                          const std::vector<AnchorConstraint>& anchors, const std::string& reason,
                          const std::vector<Eigen::Vector3d>* start = nullptr);
  // Sets up the head anchor from `vertices` (template order) at head pose `pose`.
  void SetUpHeadAnchor(const std::vector<Eigen::Vector3d>& vertices, const Eigen::Isometry3d& pose,
                       const Eigen::Vector3d& up);
  // The head anchor's pulls at this frame for the (smoothed) head pose `pose`; empty when
  // off, not set up, or without a pose.
  std::vector<AnchorConstraint> HeadAnchors(const std::optional<Eigen::Isometry3d>& pose) const;
  // The head pose the anchor uses at this frame: `head`'s, through the alpha-beta filter.
  std::optional<Eigen::Isometry3d> SmoothHeadPose(const std::optional<HeadMotion>& head);
  // Makes `rest` the template's rest shape: rest edges, graph, identity parameters.
  void SetRest(const std::vector<Eigen::Vector3d>& rest);
  // The output vertices of `fit`: its smooth vertices plus the running detail
  // offset, updated with the fit's detail steps.
  std::vector<Eigen::Vector3d> WithDetail(const NonRigidFitResult& fit);

  SequenceTrackerOptions options_;
  TemplateMesh template_;                                 // vertices = the current rest shape
  std::vector<double> template_edges_m_;                  // rest edge lengths, EdgeLengths order
  std::unique_ptr<DeformationGraph> graph_;               // built on template_.vertices
  std::vector<NodeParameters> params_, previous_params_;  // last two frames' graph parameters
  std::vector<Eigen::Vector3d> previous_;  // last frame's smooth (graph-only) vertices
  int key_frames_ = 0;                     // 0 with a template: StartFrom's, not registered yet
  int segment_ = -1;
  double rest_unmatched_share_ = 0.0;  // unmatched share of the last key-frame's fit
  std::vector<double> detail_m_;       // running detail offset per vertex, metres
  NonRigidFitOptions tracked_fit_;     // fit with the last `tracked_stages` stages only
  // The head anchor: each vertex's position and normal in the head frame when it was set up,
  // and its weight (0 = not anchored); empty until then.
  std::vector<Eigen::Vector3d> anchor_head_points_, anchor_head_normals_;
  std::vector<double> anchor_weights_;
  // The alpha-beta filter of the anchor's head pose: the last filtered pose, and its angular
  // (rad, on the left) and linear (m) velocity per frame.
  std::optional<Eigen::Isometry3d> smoothed_pose_;
  int smoothed_frames_ = 0;  // poses the filter has taken
  Eigen::Vector3d smoothed_angular_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d smoothed_linear_ = Eigen::Vector3d::Zero();
  // StartFrom's head pose at the template's frame, until the template is registered.
  std::optional<Eigen::Isometry3d> given_pose_;
};

}  // namespace hair4d
