// A dense motion prior for the tracker's initial guess from the frame's sparse image
// tracks (issue 20; ALGORITHM.md §8.2, "sparse 2D tracks as the initial guess").
//
// The constant-velocity prediction of the deformation graph misses a fast head turn by
// more than the fit's correspondence radius, and then the depth term pulls the template
// onto the wrong hair. The image tracks already see the motion: a template vertex with
// rays in two or more views (temporal/image_tracks.h) is triangulated (the least-squares
// point of its rays; dropped when the rays miss it by more than `max_ray_residual_m`),
// and the correspondences from each such vertex's predicted position to its triangulated
// one are interpolated in 3D by a thin-plate spline (temporal/thin_plate_spline.h,
// seed 004). Each graph node's translation then moves by the spline's displacement at
// the node's predicted position g_j + t_j, weighted by how near the closest
// correspondence is (d from it, R the radius: w = 1 up to R/2, then (1 − s²)² with
// s = 2d/R − 1, 0 beyond R): where the tracks are sparse the prediction stays as it
// was. The node's affine part is not changed. Metres; compute only.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <vector>

#include "temporal/deformation_graph.h"
#include "temporal/image_tracks.h"
#include "temporal/thin_plate_spline.h"

namespace hair4d {

struct TpsPriorOptions {
  bool enabled = false;  // move the tracked frame's initial guess by the spline; docs/DEFAULTS.md
  // The spline's smoothing λ (ThinPlateSplineOptions::regularisation), metres; >= 0.
  double regularisation_m = 0.01;
  // A node moves fully within half of this from the nearest correspondence, and not at
  // all this far from it, metres; > 0.
  double radius_m = 0.02;
  // Correspondences kept for the spline's solve, evenly spaced in vertex order; [4, 4000].
  int max_control_points = 500;
  // A triangulated vertex is dropped when its rays pass farther from it than this (RMS),
  // metres; > 0.
  double max_ray_residual_m = 0.002;

  // Throws OptionsError naming the field, value and rule.
  void Validate() const;
};

struct TpsPriorSummary {
  bool applied = false;                // the spline was fitted and moved the guess
  int correspondences = 0;             // triangulated vertices kept
  int control_points = 0;              // of those, used in the spline's solve
  int nodes_moved = 0;                 // graph nodes with a weight > 0
  double median_displacement_m = 0.0;  // of the correspondences, predicted → triangulated
  double seconds = 0.0;                // triangulation, spline and node update
};

// The least-squares point of each vertex's rays (vertices with rays from two or more
// views whose RMS distance to the point is within `max_ray_residual_m`), in ascending
// vertex order. Output `vertices` and `points` have the same length.
void TriangulateRays(const std::vector<RayConstraint>& rays, double max_ray_residual_m,
                     std::vector<int>* vertices, std::vector<Eigen::Vector3d>* points);

// The graph's parameters `predicted` (one per node, e.g. the constant-velocity
// extrapolation) with each node's translation moved by the prior; `rays` are this
// frame's image tracks of the graph's rest vertices. `predicted` unchanged, and
// `summary->applied` false, when the prior is off or the spline cannot be fitted
// (fewer than 4 correspondences, or all on one plane).
std::vector<NodeParameters> TpsMotionPrior(const DeformationGraph& graph,
                                           const std::vector<NodeParameters>& predicted,
                                           const std::vector<RayConstraint>& rays,
                                           const TpsPriorOptions& options,
                                           TpsPriorSummary* summary = nullptr);

// What the head pose (e.g. temporal/head_tracker.h) tells the tracker about a frame: the
// head's rigid motion from the last tracked frame to this one and its pose at this frame
// (world_from_head), each when known, and the world's up direction.
struct HeadMotion {
  std::optional<Eigen::Isometry3d> motion;
  std::optional<Eigen::Isometry3d> pose;
  Eigen::Vector3d up = Eigen::Vector3d::UnitY();
};

// The last frame's node parameters `last` moved rigidly by the head's motion (A ← R A,
// t ← R (g + t) + T − g for a node at g), blended into the constant-velocity `predicted` by a
// weight that rises with the node's height (HeightWeights): 0 below the nodes' lower quartile along
// `up`, 1 above their upper quartile (the upper hair moves with the head; the hair below lags). Per
// point, a weight that rises with its height along `up`: 0 at or below the points' lower quartile,
// 1 at or above their upper quartile, linear between (all 1 when they are level).
std::vector<double> HeightWeights(const std::vector<Eigen::Vector3d>& points,
                                  const Eigen::Vector3d& up);

// `predicted` unchanged when head.motion is unknown.
std::vector<NodeParameters> HeadMotionPrior(const DeformationGraph& graph,
                                            const std::vector<NodeParameters>& last,
                                            const std::vector<NodeParameters>& predicted,
                                            const HeadMotion& head);

}  // namespace hair4d
