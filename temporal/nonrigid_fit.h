// Non-rigid fitting of a template surface to a target point set (ALGORITHM.md
// §7 and §8.2), after Li et al. 2009 and Sumner et al. 2007: an embedded
// deformation graph solved with Ceres, correspondences from a kd-tree
// (point-to-point plus point-to-plane), pairs rejected when far apart or when
// normals disagree, stiffness relaxed from stiff to soft within the fit, then a
// per-vertex detail step along the normals. Topology never changes: the output
// has one position per input vertex. Metres throughout; compute only.
#pragma once

#include <ceres/cost_function.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <vector>

#include "temporal/deformation_graph.h"
#include "temporal/image_tracks.h"

namespace hair4d {

// Target samples: points with unit normals (e.g. back-projected depth pixels).
struct SurfaceSamples {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3d> normals;
};

// A soft pull of one vertex toward a point: where an outside estimate puts it, e.g. the
// head's rigid motion since the template's frame (temporal/sequence_tracker.h).
struct AnchorConstraint {
  int vertex = -1;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  double weight = 0.0;  // residual weight (residual in metres); >= 0
  // When not zero, a unit surface normal: only the offset across it (along the surface)
  // pulls, and the depth samples alone set the vertex's depth along it.
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
};

struct NonRigidFitOptions {
  DeformationGraphOptions graph;
  // Stiffness schedule, relaxed within the fit: one stage per entry. E_rigid
  // weight (unitless, per node, residual scaled by node spacing); >= 0.
  std::vector<double> rigid_weights = {1000.0, 100.0, 10.0};
  // E_smooth weight per graph edge (residual in metres), one per stage; >= 0.
  std::vector<double> smooth_weights = {100.0, 10.0, 2.0};
  double point_weight = 0.1;      // point-to-point weight per vertex; >= 0
  double plane_weight = 1.0;      // point-to-plane weight per vertex; >= 0
  int icp_iterations = 1;         // correspondence updates per stage; [1, 50]
  int max_solver_iterations = 5;  // Ceres iterations per correspondence set; [1, 200]
  // Every n-th matched vertex (in vertex order) becomes a residual of the graph solve;
  // the detail step and the residuals still use every vertex; [1, 16]; docs/DEFAULTS.md.
  int fit_vertex_stride = 16;
  double max_distance_m = 0.01;        // reject pairs farther apart, metres; > 0
  double max_normal_angle_deg = 60.0;  // reject pairs whose normals differ more; (0, 180]
  // Viewing rays of image tracks (temporal/image_tracks.h), in every stage: weight per
  // ray (residual in metres); >= 0; docs/DEFAULTS.md.
  double ray_weight = 10.0;
  // Huber scale of a ray's robust loss, metres (a wrong track pulls at most linearly);
  // >= 0, 0 = plain least squares.
  double ray_loss_m = 0.001;
  // Huber scale of an anchor's robust loss (AnchorConstraint), metres: hair that moves away
  // from its anchor is pulled at most linearly; >= 0, 0 = plain least squares.
  double anchor_loss_m = 0.01;
  bool detail_step = true;      // per-vertex step along the normal at the end
  double max_detail_m = 0.002;  // bound of that step, metres; >= 0
  int num_threads = 2;          // Ceres threads; [1, 64]

  // Throws OptionsError naming the field, value and rule.
  void Validate() const;
};

struct NonRigidFitSummary {
  double mean_residual_m = 0.0;  // mean point-to-plane distance of matched vertices
  double unmatched_share = 0.0;  // vertices without an accepted correspondence, [0,1]
  int num_nodes = 0;
  int solver_iterations = 0;  // Ceres iterations, summed
  int rays = 0;               // viewing rays of image tracks used
  int anchors = 0;            // anchor constraints used
  double seconds = 0.0;
};

struct NonRigidFitResult {
  std::vector<NodeParameters> parameters;      // the graph's node parameters after the fit
  std::vector<Eigen::Vector3d> vertices;       // graph deformation plus the detail step
  std::vector<Eigen::Vector3d> base_vertices;  // graph deformation only (smooth)
  // The detail step of each vertex along its normal on base_vertices, metres;
  // NaN where none was taken (vertices = base_vertices + detail_m · normal).
  std::vector<double> detail_m;
  // Point-to-plane distance of each vertex to its correspondence after the fit,
  // metres; NaN where no correspondence was accepted.
  std::vector<double> vertex_residual_m;
  NonRigidFitSummary summary;
};

// Per-vertex unit normals of a triangle mesh (area-weighted face normals).
std::vector<Eigen::Vector3d> VertexNormals(const std::vector<Eigen::Vector3d>& vertices,
                                           const std::vector<std::array<int, 3>>& triangles);

// Fits the mesh (`vertices`, `triangles`) to `target`, starting at `vertices`.
// `rays` (optional) are image tracks of the vertices into the frame of `target`, `anchors`
// (optional) soft pulls of vertices toward points, in every stage.
NonRigidFitResult FitNonRigid(const std::vector<Eigen::Vector3d>& vertices,
                              const std::vector<std::array<int, 3>>& triangles,
                              const SurfaceSamples& target, const NonRigidFitOptions& options,
                              const std::vector<RayConstraint>& rays = {},
                              const std::vector<AnchorConstraint>& anchors = {});

// Fits the rest vertices of `graph` (a mesh with `triangles`) to `target`,
// starting from node parameters `initial` (one per node; e.g. a
// constant-velocity extrapolation of the previous frames'). The graph and its
// vertex weights are reused, so a tracker builds them once per template, and
// the stiffness terms hold the template's own shape, not the last frame's.
NonRigidFitResult FitGraph(const DeformationGraph& graph,
                           const std::vector<std::array<int, 3>>& triangles,
                           const SurfaceSamples& target, const NonRigidFitOptions& options,
                           std::vector<NodeParameters> initial,
                           const std::vector<RayConstraint>& rays = {},
                           const std::vector<AnchorConstraint>& anchors = {});

struct RigidAlignOptions {
  int iterations = 20;           // ICP iterations; [1, 200]
  double max_distance_m = 0.05;  // ignore pairs farther apart, metres; > 0
  double trim_share = 0.8;       // keep this share of the closest pairs per iteration; (0, 1]
  // Throws OptionsError naming the field, value and rule.
  void Validate() const;
};

// Rigid point-to-point ICP (Besl and McKay 1992, trimmed; Kabsch/Umeyama step):
// the motion that brings `vertices` onto `target`. Identity when nothing pairs.
// Used to re-register a template at a key-frame after a jump too large for the
// non-rigid fit's correspondence radius.
Eigen::Isometry3d RigidAlign(const std::vector<Eigen::Vector3d>& vertices,
                             const SurfaceSamples& target, const RigidAlignOptions& options);

// Ceres cost functors, exposed for the gradient check in tests.
namespace internal {

// Residuals of one vertex against its correspondence: sqrt(w_point)·(v' − p) (3)
// and sqrt(w_plane)·n·(v' − p) (1), v' blended from `num_nodes` node blocks.
struct FitResidual {
  Eigen::Vector3d rest, point, normal;
  std::vector<Eigen::Vector3d> nodes;
  std::vector<double> weights;
  double sqrt_point_weight, sqrt_plane_weight;

  template <typename T>
  bool operator()(T const* const* params, T* residuals) const {
    T moved[3] = {T(0), T(0), T(0)};
    for (size_t i = 0; i < nodes.size(); ++i) {
      T one[3];
      ApplyNode(params[i], rest.data(), nodes[i].data(), one);
      for (int r = 0; r < 3; ++r) moved[r] += T(weights[i]) * one[r];
    }
    T diff[3];
    for (int r = 0; r < 3; ++r) diff[r] = moved[r] - T(point[r]);
    for (int r = 0; r < 3; ++r) residuals[r] = T(sqrt_point_weight) * diff[r];
    residuals[3] = T(sqrt_plane_weight) *
                   (T(normal[0]) * diff[0] + T(normal[1]) * diff[1] + T(normal[2]) * diff[2]);
    return true;
  }
};

// A residual S·(v' − p) of one vertex, linear in the node parameters, with
// analytic Jacobians (exact and cheap): S is rows×3, p a point, v' blended
// from the vertex's node blocks as in FitResidual.
class LinearVertexCost : public ceres::CostFunction {
 public:
  LinearVertexCost(Eigen::Matrix<double, Eigen::Dynamic, 3> S, Eigen::Vector3d point,
                   Eigen::Vector3d rest, std::vector<Eigen::Vector3d> nodes,
                   std::vector<double> weights);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  Eigen::Matrix<double, Eigen::Dynamic, 3> S_;
  Eigen::Vector3d point_, rest_;
  std::vector<Eigen::Vector3d> nodes_;
  std::vector<double> weights_;
};

// The fit residual as a LinearVertexCost (what FitGraph uses):
// S = [sqrt(w_point)·I; sqrt(w_plane)·nᵀ].
class FitCost : public LinearVertexCost {
 public:
  explicit FitCost(const FitResidual& residual);
};

// Distance of the moved vertex from a viewing ray (temporal/image_tracks.h):
// sqrt(w)·[e1 e2]ᵀ(v' − o) with e1, e2 orthonormal across the direction d,
// 2 residuals whose norm is sqrt(w) times the distance, metres.
class RayCost : public LinearVertexCost {
 public:
  RayCost(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double sqrt_weight,
          Eigen::Vector3d rest, std::vector<Eigen::Vector3d> nodes, std::vector<double> weights);
};

// E_rigid of one node: columns of A orthonormal (6 residuals), scaled.
struct RigidResidual {
  double scale;
  template <typename T>
  bool operator()(const T* p, T* r) const {
    const T c[3][3] = {{p[0], p[3], p[6]}, {p[1], p[4], p[7]}, {p[2], p[5], p[8]}};
    auto dot = [&](int a, int b) {
      return c[a][0] * c[b][0] + c[a][1] * c[b][1] + c[a][2] * c[b][2];
    };
    r[0] = T(scale) * dot(0, 1);
    r[1] = T(scale) * dot(0, 2);
    r[2] = T(scale) * dot(1, 2);
    r[3] = T(scale) * (T(1) - dot(0, 0));
    r[4] = T(scale) * (T(1) - dot(1, 1));
    r[5] = T(scale) * (T(1) - dot(2, 2));
    return true;
  }
};

// E_smooth of an edge (j, k): node j's transform applied to g_k should land
// where node k moves g_k (3 residuals), scaled.
struct SmoothResidual {
  Eigen::Vector3d node_j, node_k;
  double scale;
  template <typename T>
  bool operator()(const T* pj, const T* pk, T* r) const {
    T by_j[3];
    ApplyNode(pj, node_k.data(), node_j.data(), by_j);
    for (int i = 0; i < 3; ++i) r[i] = T(scale) * (by_j[i] - (T(node_k[i]) + pk[9 + i]));
    return true;
  }
};

}  // namespace internal
}  // namespace hair4d
