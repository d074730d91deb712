#include "temporal/nonrigid_fit.h"

#include <ceres/ceres.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <limits>

#include "core/geometry/nearest_neighbors.h"
#include "core/util/error.h"

namespace hair4d {

void NonRigidFitOptions::Validate() const {
  graph.Validate();
  auto fail = [](const std::string& field, const std::string& value, const std::string& rule) {
    throw OptionsError("NonRigidFitOptions." + field, value + " " + rule);
  };
  if (rigid_weights.empty() || rigid_weights.size() != smooth_weights.size()) {
    fail("rigid_weights", std::to_string(rigid_weights.size()) + " stages",
         "must be non-empty and as many as smooth_weights (" +
             std::to_string(smooth_weights.size()) + ")");
  }
  for (double w : rigid_weights) {
    if (!(w >= 0)) fail("rigid_weights", std::to_string(w), "must be >= 0");
  }
  for (double w : smooth_weights) {
    if (!(w >= 0)) fail("smooth_weights", std::to_string(w), "must be >= 0");
  }
  if (!(point_weight >= 0)) fail("point_weight", std::to_string(point_weight), "must be >= 0");
  if (!(plane_weight >= 0)) fail("plane_weight", std::to_string(plane_weight), "must be >= 0");
  if (icp_iterations < 1 || icp_iterations > 50) {
    fail("icp_iterations", std::to_string(icp_iterations), "must be in [1, 50]");
  }
  if (max_solver_iterations < 1 || max_solver_iterations > 200) {
    fail("max_solver_iterations", std::to_string(max_solver_iterations), "must be in [1, 200]");
  }
  if (fit_vertex_stride < 1 || fit_vertex_stride > 16) {
    fail("fit_vertex_stride", std::to_string(fit_vertex_stride), "must be in [1, 16]");
  }
  if (!(max_distance_m > 0)) fail("max_distance_m", std::to_string(max_distance_m), "must be > 0");
  if (!(max_normal_angle_deg > 0 && max_normal_angle_deg <= 180)) {
    fail("max_normal_angle_deg", std::to_string(max_normal_angle_deg), "must be in (0, 180]");
  }
  if (!(ray_weight >= 0)) fail("ray_weight", std::to_string(ray_weight), "must be >= 0");
  if (!(ray_loss_m >= 0)) fail("ray_loss_m", std::to_string(ray_loss_m), "must be >= 0");
  if (!(anchor_loss_m >= 0)) fail("anchor_loss_m", std::to_string(anchor_loss_m), "must be >= 0");
  if (!(max_detail_m >= 0)) fail("max_detail_m", std::to_string(max_detail_m), "must be >= 0");
  if (num_threads < 1 || num_threads > 64) {
    fail("num_threads", std::to_string(num_threads), "must be in [1, 64]");
  }
}

std::vector<Eigen::Vector3d> VertexNormals(const std::vector<Eigen::Vector3d>& vertices,
                                           const std::vector<std::array<int, 3>>& triangles) {
  std::vector<Eigen::Vector3d> normals(vertices.size(), Eigen::Vector3d::Zero());
  for (const auto& t : triangles) {
    const Eigen::Vector3d n =
        (vertices[t[1]] - vertices[t[0]]).cross(vertices[t[2]] - vertices[t[0]]);
    for (int i : t) normals[i] += n;  // |n| = 2·area: area weighting
  }
  for (auto& n : normals) {
    const double len = n.norm();
    n = len > 0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
  }
  return normals;
}

namespace internal {

LinearVertexCost::LinearVertexCost(Eigen::Matrix<double, Eigen::Dynamic, 3> S,
                                   Eigen::Vector3d point, Eigen::Vector3d rest,
                                   std::vector<Eigen::Vector3d> nodes, std::vector<double> weights)
    : S_(std::move(S)),
      point_(std::move(point)),
      rest_(std::move(rest)),
      nodes_(std::move(nodes)),
      weights_(std::move(weights)) {
  set_num_residuals(static_cast<int>(S_.rows()));
  for (size_t i = 0; i < nodes_.size(); ++i) mutable_parameter_block_sizes()->push_back(12);
}

bool LinearVertexCost::Evaluate(double const* const* parameters, double* residuals,
                                double** jacobians) const {
  Eigen::Vector3d moved = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < nodes_.size(); ++i) {
    double one[3];
    ApplyNode(parameters[i], rest_.data(), nodes_[i].data(), one);
    moved += weights_[i] * Eigen::Vector3d(one[0], one[1], one[2]);
  }
  const int rows = static_cast<int>(S_.rows());
  Eigen::Map<Eigen::VectorXd>(residuals, rows) = S_ * (moved - point_);
  if (jacobians == nullptr) return true;
  for (size_t i = 0; i < nodes_.size(); ++i) {
    double* J = jacobians[i];  // rows x 12, row-major
    if (J == nullptr) continue;
    std::fill(J, J + rows * 12, 0.0);
    const Eigen::Vector3d d = rest_ - nodes_[i];
    const double w = weights_[i];
    // d v'_k / d A[k][c] = w d_c ;  d v'_k / d t[k] = w
    for (int r = 0; r < rows; ++r) {
      for (int k = 0; k < 3; ++k) {
        const double s = S_(r, k) * w;
        for (int c = 0; c < 3; ++c) J[r * 12 + 3 * k + c] = s * d[c];
        J[r * 12 + 9 + k] = s;
      }
    }
  }
  return true;
}

namespace {

Eigen::Matrix<double, Eigen::Dynamic, 3> FitMatrix(const FitResidual& r) {
  Eigen::Matrix<double, Eigen::Dynamic, 3> S(4, 3);
  S.topRows<3>() = r.sqrt_point_weight * Eigen::Matrix3d::Identity();
  S.row(3) = r.sqrt_plane_weight * r.normal.transpose();
  return S;
}

}  // namespace

FitCost::FitCost(const FitResidual& r)
    : LinearVertexCost(FitMatrix(r), r.point, r.rest, r.nodes, r.weights) {}

namespace {

// Two orthonormal rows across the unit `direction`: ‖S x‖ is the distance of
// x from the line along it, with two rows where I − d dᵀ needs three.
Eigen::Matrix<double, Eigen::Dynamic, 3> AcrossRay(const Eigen::Vector3d& direction) {
  const Eigen::Vector3d d = direction.normalized();
  const Eigen::Vector3d helper =
      std::abs(d.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d e1 = d.cross(helper).normalized();
  Eigen::Matrix<double, Eigen::Dynamic, 3> s(2, 3);
  s.row(0) = e1.transpose();
  s.row(1) = d.cross(e1).transpose();
  return s;
}

}  // namespace

RayCost::RayCost(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                 double sqrt_weight, Eigen::Vector3d rest, std::vector<Eigen::Vector3d> nodes,
                 std::vector<double> weights)
    : LinearVertexCost(sqrt_weight * AcrossRay(direction), origin, std::move(rest),
                       std::move(nodes), std::move(weights)) {}

}  // namespace internal

namespace {

struct Correspondence {
  int vertex;
  int target;
};

std::vector<Correspondence> FindCorrespondences(const std::vector<Eigen::Vector3d>& vertices,
                                                const std::vector<Eigen::Vector3d>& normals,
                                                const SurfaceSamples& target,
                                                const NearestNeighbors3d& index,
                                                const NonRigidFitOptions& options) {
  std::vector<Eigen::Vector3f> queries;
  queries.reserve(vertices.size());
  for (const auto& v : vertices) queries.push_back(v.cast<float>());
  const auto nearest = index.Nearest(queries);
  const double min_cos = std::cos(options.max_normal_angle_deg * M_PI / 180.0);
  std::vector<Correspondence> out;
  for (size_t v = 0; v < vertices.size(); ++v) {
    const auto& n = nearest[v];
    if (n.index < 0 || n.distance_m > options.max_distance_m) continue;
    if (normals[v].squaredNorm() > 0 && target.normals[n.index].squaredNorm() > 0 &&
        normals[v].dot(target.normals[n.index]) < min_cos) {
      continue;
    }
    out.push_back({static_cast<int>(v), n.index});
  }
  return out;
}

}  // namespace

NonRigidFitResult FitNonRigid(const std::vector<Eigen::Vector3d>& vertices,
                              const std::vector<std::array<int, 3>>& triangles,
                              const SurfaceSamples& target, const NonRigidFitOptions& options,
                              const std::vector<RayConstraint>& rays,
                              const std::vector<AnchorConstraint>& anchors) {
  options.Validate();
  if (vertices.empty() || target.points.empty()) {
    NonRigidFitResult result;
    result.vertices = vertices;
    result.base_vertices = vertices;
    result.vertex_residual_m.assign(vertices.size(), std::numeric_limits<double>::quiet_NaN());
    result.detail_m = result.vertex_residual_m;
    result.summary.unmatched_share = vertices.empty() ? 0.0 : 1.0;
    return result;
  }
  const DeformationGraph graph(vertices, options.graph);
  return FitGraph(graph, triangles, target, options, graph.IdentityParameters(), rays, anchors);
}

NonRigidFitResult FitGraph(const DeformationGraph& graph,
                           const std::vector<std::array<int, 3>>& triangles,
                           const SurfaceSamples& target, const NonRigidFitOptions& options,
                           std::vector<NodeParameters> initial,
                           const std::vector<RayConstraint>& rays,
                           const std::vector<AnchorConstraint>& anchors) {
  options.Validate();
  assert(static_cast<int>(initial.size()) == graph.num_nodes());
  const auto start = std::chrono::steady_clock::now();
  const std::vector<Eigen::Vector3d>& vertices = graph.rest_vertices();
  std::vector<NodeParameters> params = std::move(initial);
  NonRigidFitResult result;
  result.summary.num_nodes = graph.num_nodes();
  result.vertex_residual_m.assign(vertices.size(), std::numeric_limits<double>::quiet_NaN());
  result.detail_m.assign(vertices.size(), std::numeric_limits<double>::quiet_NaN());
  if (vertices.empty() || target.points.empty()) {
    result.vertices = graph.DeformAll(params);
    result.base_vertices = result.vertices;
    result.parameters = std::move(params);
    result.summary.unmatched_share = vertices.empty() ? 0.0 : 1.0;
    return result;
  }
  std::vector<Eigen::Vector3f> target_points;
  target_points.reserve(target.points.size());
  for (const auto& p : target.points) target_points.push_back(p.cast<float>());
  const NearestNeighbors3d index(target_points);

  for (size_t stage = 0; stage < options.rigid_weights.size(); ++stage) {
    for (int iteration = 0; iteration < options.icp_iterations; ++iteration) {
      const std::vector<Eigen::Vector3d> current = graph.DeformAll(params);
      const auto correspondences =
          FindCorrespondences(current, VertexNormals(current, triangles), target, index, options);
      if (correspondences.empty()) break;

      ceres::Problem problem;
      for (auto& p : params) problem.AddParameterBlock(p.data(), 12);
      for (size_t ci = 0; ci < correspondences.size(); ci += options.fit_vertex_stride) {
        const Correspondence& c = correspondences[ci];
        internal::FitResidual residual;
        residual.rest = vertices[c.vertex];
        residual.point = target.points[c.target];
        residual.normal = target.normals[c.target];
        residual.sqrt_point_weight = std::sqrt(options.point_weight);
        residual.sqrt_plane_weight = std::sqrt(options.plane_weight);
        std::vector<double*> blocks;
        for (size_t i = 0; i < graph.VertexNodes(c.vertex).size(); ++i) {
          const int j = graph.VertexNodes(c.vertex)[i];
          residual.nodes.push_back(graph.nodes()[j]);
          residual.weights.push_back(graph.VertexWeights(c.vertex)[i]);
          blocks.push_back(params[j].data());
        }
        problem.AddResidualBlock(new internal::FitCost(residual), nullptr, blocks);
      }
      if (options.ray_weight > 0) {
        const double sqrt_ray_weight = std::sqrt(options.ray_weight);
        for (const RayConstraint& ray : rays) {
          if (ray.vertex < 0 || ray.vertex >= static_cast<int>(vertices.size())) continue;
          std::vector<Eigen::Vector3d> nodes;
          std::vector<double*> blocks;
          for (int j : graph.VertexNodes(ray.vertex)) {
            nodes.push_back(graph.nodes()[j]);
            blocks.push_back(params[j].data());
          }
          problem.AddResidualBlock(new internal::RayCost(ray.origin, ray.direction, sqrt_ray_weight,
                                                         vertices[ray.vertex], std::move(nodes),
                                                         graph.VertexWeights(ray.vertex)),
                                   options.ray_loss_m > 0
                                       ? new ceres::HuberLoss(sqrt_ray_weight * options.ray_loss_m)
                                       : nullptr,
                                   blocks);
        }
      }
      for (const AnchorConstraint& anchor : anchors) {
        if (anchor.vertex < 0 || anchor.vertex >= static_cast<int>(vertices.size()) ||
            !(anchor.weight > 0)) {
          continue;
        }
        const double sqrt_weight = std::sqrt(anchor.weight);
        std::vector<Eigen::Vector3d> nodes;
        std::vector<double*> blocks;
        for (int j : graph.VertexNodes(anchor.vertex)) {
          nodes.push_back(graph.nodes()[j]);
          blocks.push_back(params[j].data());
        }
        Eigen::Matrix<double, Eigen::Dynamic, 3> across =
            anchor.normal.squaredNorm() > 0
                ? internal::AcrossRay(anchor.normal)
                : Eigen::Matrix<double, Eigen::Dynamic, 3>(Eigen::Matrix3d::Identity());
        problem.AddResidualBlock(
            new internal::LinearVertexCost(sqrt_weight * across, anchor.point,
                                           vertices[anchor.vertex], std::move(nodes),
                                           graph.VertexWeights(anchor.vertex)),
            options.anchor_loss_m > 0 ? new ceres::HuberLoss(sqrt_weight * options.anchor_loss_m)
                                      : nullptr,
            blocks);
      }
      const double rigid_scale =
          std::sqrt(options.rigid_weights[stage]) * options.graph.node_spacing_m;
      for (auto& p : params) {
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<internal::RigidResidual, 6, 12>(
                                     new internal::RigidResidual{rigid_scale}),
                                 nullptr, p.data());
      }
      const double smooth_scale = std::sqrt(options.smooth_weights[stage]);
      for (const auto& [j, k] : graph.edges()) {
        for (const auto& [a, b] : {std::pair<int, int>{j, k}, std::pair<int, int>{k, j}}) {
          problem.AddResidualBlock(
              new ceres::AutoDiffCostFunction<internal::SmoothResidual, 3, 12, 12>(
                  new internal::SmoothResidual{graph.nodes()[a], graph.nodes()[b], smooth_scale}),
              nullptr, params[a].data(), params[b].data());
        }
      }
      ceres::Solver::Options solver;
      solver.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
      solver.max_num_iterations = options.max_solver_iterations;
      solver.num_threads = options.num_threads;
      solver.logging_type = ceres::SILENT;
      ceres::Solver::Summary summary;
      ceres::Solve(solver, &problem, &summary);
      result.summary.solver_iterations += static_cast<int>(summary.iterations.size());
    }
  }

  result.vertices = graph.DeformAll(params);
  result.base_vertices = result.vertices;
  result.parameters = params;
  const std::vector<Eigen::Vector3d> normals = VertexNormals(result.vertices, triangles);
  const auto correspondences =
      FindCorrespondences(result.vertices, normals, target, index, options);
  double residual_sum = 0;
  for (const Correspondence& c : correspondences) {
    const Eigen::Vector3d& n = target.normals[c.target];
    const double along = n.dot(target.points[c.target] - result.vertices[c.vertex]);
    if (options.detail_step && normals[c.vertex].squaredNorm() > 0) {
      // Move along the vertex normal to the target's tangent plane, bounded.
      const double denom = n.dot(normals[c.vertex]);
      if (std::abs(denom) > 0.3) {
        const double step = std::clamp(along / denom, -options.max_detail_m, options.max_detail_m);
        result.vertices[c.vertex] += step * normals[c.vertex];
        result.detail_m[c.vertex] = step;
      }
    }
    const double residual = std::abs(n.dot(target.points[c.target] - result.vertices[c.vertex]));
    result.vertex_residual_m[c.vertex] = residual;
    residual_sum += residual;
  }
  result.summary.unmatched_share =
      1.0 - static_cast<double>(correspondences.size()) / vertices.size();
  result.summary.rays = options.ray_weight > 0 ? static_cast<int>(rays.size()) : 0;
  result.summary.anchors = static_cast<int>(
      std::count_if(anchors.begin(), anchors.end(), [&](const AnchorConstraint& a) {
        return a.vertex >= 0 && a.vertex < static_cast<int>(vertices.size()) && a.weight > 0;
      }));
  result.summary.mean_residual_m =
      correspondences.empty() ? 0.0 : residual_sum / correspondences.size();
  result.summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

void RigidAlignOptions::Validate() const {
  if (iterations < 1 || iterations > 200) {
    throw OptionsError("RigidAlignOptions.iterations",
                       std::to_string(iterations) + " must be in [1, 200]");
  }
  if (!(max_distance_m > 0)) {
    throw OptionsError("RigidAlignOptions.max_distance_m",
                       std::to_string(max_distance_m) + " must be > 0");
  }
  if (!(trim_share > 0 && trim_share <= 1)) {
    throw OptionsError("RigidAlignOptions.trim_share",
                       std::to_string(trim_share) + " must be in (0, 1]");
  }
}

Eigen::Isometry3d RigidAlign(const std::vector<Eigen::Vector3d>& vertices,
                             const SurfaceSamples& target, const RigidAlignOptions& options) {
  options.Validate();
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  if (vertices.empty() || target.points.empty()) return motion;
  std::vector<Eigen::Vector3f> target_points;
  target_points.reserve(target.points.size());
  for (const auto& p : target.points) target_points.push_back(p.cast<float>());
  const NearestNeighbors3d index(target_points);
  std::vector<Eigen::Vector3f> queries(vertices.size());
  for (int iteration = 0; iteration < options.iterations; ++iteration) {
    for (size_t v = 0; v < vertices.size(); ++v) queries[v] = (motion * vertices[v]).cast<float>();
    const auto nearest = index.Nearest(queries);
    std::vector<std::pair<float, int>> pairs;
    for (size_t v = 0; v < vertices.size(); ++v) {
      if (nearest[v].index >= 0 && nearest[v].distance_m <= options.max_distance_m) {
        pairs.emplace_back(nearest[v].distance_m, static_cast<int>(v));
      }
    }
    if (pairs.size() < 3) break;
    const size_t keep = std::max<size_t>(3, static_cast<size_t>(options.trim_share * pairs.size()));
    std::nth_element(pairs.begin(), pairs.begin() + (keep - 1), pairs.end());
    Eigen::Matrix3Xd from(3, keep), to(3, keep);
    for (size_t i = 0; i < keep; ++i) {
      const int v = pairs[i].second;
      from.col(i) = motion * vertices[v];
      to.col(i) = target.points[nearest[v].index];
    }
    const Eigen::Isometry3d step(Eigen::umeyama(from, to, false));
    motion = step * motion;
    if (step.translation().norm() < 1e-7 && Eigen::AngleAxisd(step.rotation()).angle() < 1e-6) {
      break;
    }
  }
  return motion;
}

}  // namespace hair4d
