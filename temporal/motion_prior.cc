#include "temporal/motion_prior.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "core/geometry/nearest_neighbors.h"
#include "core/util/error.h"
#include "core/util/statistics.h"

namespace hair4d {

void TpsPriorOptions::Validate() const {
  auto fail = [](const std::string& field, double value, const std::string& rule) {
    throw OptionsError("TpsPriorOptions." + field, std::to_string(value) + " " + rule);
  };
  if (!(regularisation_m >= 0) || !std::isfinite(regularisation_m)) {
    fail("regularisation_m", regularisation_m, "must be >= 0");
  }
  if (!(radius_m > 0) || !std::isfinite(radius_m)) fail("radius_m", radius_m, "must be > 0");
  if (max_control_points < 4 || max_control_points > 4000) {
    fail("max_control_points", max_control_points, "must be in [4, 4000]");
  }
  if (!(max_ray_residual_m > 0)) fail("max_ray_residual_m", max_ray_residual_m, "must be > 0");
}

namespace {

// Rays of one vertex closer to parallel than this (smallest eigenvalue of Σ(I − d dᵀ),
// 0 for parallel rays, up to 2/3 of the ray count for orthogonal ones) do not fix a point.
constexpr double kMinRayConditioning = 1e-3;

}  // namespace

void TriangulateRays(const std::vector<RayConstraint>& rays, double max_ray_residual_m,
                     std::vector<int>* vertices, std::vector<Eigen::Vector3d>* points) {
  vertices->clear();
  points->clear();
  std::vector<int> order(rays.size());
  for (size_t i = 0; i < rays.size(); ++i) order[i] = static_cast<int>(i);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return rays[a].vertex < rays[b].vertex; });
  for (size_t begin = 0; begin < order.size();) {
    size_t end = begin;
    while (end < order.size() && rays[order[end]].vertex == rays[order[begin]].vertex) ++end;
    if (end - begin >= 2) {
      // Σ (I − d dᵀ)(x − o) = 0.
      Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
      Eigen::Vector3d right = Eigen::Vector3d::Zero();
      for (size_t i = begin; i < end; ++i) {
        const RayConstraint& ray = rays[order[i]];
        const Eigen::Vector3d d = ray.direction.normalized();
        const Eigen::Matrix3d across = Eigen::Matrix3d::Identity() - d * d.transpose();
        normal += across;
        right += across * ray.origin;
      }
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(normal, Eigen::EigenvaluesOnly);
      if (eigen.eigenvalues()(0) > kMinRayConditioning) {
        const Eigen::Vector3d x = normal.ldlt().solve(right);
        double squared = 0.0;
        for (size_t i = begin; i < end; ++i) {
          const RayConstraint& ray = rays[order[i]];
          const Eigen::Vector3d d = ray.direction.normalized();
          const Eigen::Vector3d off = x - ray.origin;
          squared += (off - off.dot(d) * d).squaredNorm();
        }
        if (x.allFinite() && std::sqrt(squared / (end - begin)) <= max_ray_residual_m) {
          vertices->push_back(rays[order[begin]].vertex);
          points->push_back(x);
        }
      }
    }
    begin = end;
  }
}

std::vector<NodeParameters> TpsMotionPrior(const DeformationGraph& graph,
                                           const std::vector<NodeParameters>& predicted,
                                           const std::vector<RayConstraint>& rays,
                                           const TpsPriorOptions& options,
                                           TpsPriorSummary* summary) {
  options.Validate();
  const auto start = std::chrono::steady_clock::now();
  TpsPriorSummary local;
  TpsPriorSummary& s = summary ? *summary : local;
  s = TpsPriorSummary{};
  auto done = [&](std::vector<NodeParameters> out) {
    s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return out;
  };
  if (!options.enabled || rays.empty()) return done(predicted);

  std::vector<int> vertices;
  std::vector<Eigen::Vector3d> triangulated;
  TriangulateRays(rays, options.max_ray_residual_m, &vertices, &triangulated);
  const int num_rest = static_cast<int>(graph.rest_vertices().size());
  std::vector<Eigen::Vector3d> sources, targets;
  std::vector<double> lengths;
  for (size_t i = 0; i < vertices.size(); ++i) {
    if (vertices[i] < 0 || vertices[i] >= num_rest) continue;
    sources.push_back(graph.Deform(vertices[i], predicted));
    targets.push_back(triangulated[i]);
    lengths.push_back((targets.back() - sources.back()).norm());
  }
  s.correspondences = static_cast<int>(sources.size());
  if (!lengths.empty()) s.median_displacement_m = Quantile(lengths, 0.5);

  ThinPlateSplineOptions spline_options;
  spline_options.regularisation = options.regularisation_m;
  spline_options.max_control_points = options.max_control_points;
  const ThinPlateSpline spline(sources, targets, spline_options);
  s.control_points = spline.summary().control_points;
  if (!spline.fitted()) return done(predicted);

  // Nearness to the tracks from every correspondence, not only the solve's control points.
  std::vector<Eigen::Vector3f> anchors;
  anchors.reserve(sources.size());
  for (const auto& p : sources) anchors.push_back(p.cast<float>());
  const NearestNeighbors3d index(std::move(anchors));
  std::vector<Eigen::Vector3d> node_positions(graph.num_nodes());
  std::vector<Eigen::Vector3f> queries(graph.num_nodes());
  for (int j = 0; j < graph.num_nodes(); ++j) {
    node_positions[j] =
        graph.nodes()[j] + Eigen::Vector3d(predicted[j][9], predicted[j][10], predicted[j][11]);
    queries[j] = node_positions[j].cast<float>();
  }
  const std::vector<NearestNeighbors3d::Neighbor> nearest = index.Nearest(queries);
  std::vector<NodeParameters> out = predicted;
  for (int j = 0; j < graph.num_nodes(); ++j) {
    if (nearest[j].index < 0) continue;
    const double ratio = nearest[j].distance_m / options.radius_m;
    if (ratio >= 1) continue;
    const double fade = std::max(0.0, 2 * ratio - 1);  // 0 within half the radius
    const double weight = (1 - fade * fade) * (1 - fade * fade);
    const Eigen::Vector3d move = weight * spline.Displacement(node_positions[j]);
    for (int k = 0; k < 3; ++k) out[j][9 + k] += move(k);
    ++s.nodes_moved;
  }
  s.applied = true;
  return done(std::move(out));
}

std::vector<double> HeightWeights(const std::vector<Eigen::Vector3d>& points,
                                  const Eigen::Vector3d& up) {
  const int n = static_cast<int>(points.size());
  std::vector<double> heights(n);
  for (int j = 0; j < n; ++j) heights[j] = up.dot(points[j]);
  std::vector<double> sorted = heights;
  std::sort(sorted.begin(), sorted.end());
  std::vector<double> w(n, 1.0);
  if (n == 0) return w;
  const double lo = sorted[(n - 1) / 4], hi = sorted[(3 * (n - 1)) / 4];
  if (!(hi > lo)) return w;
  for (int j = 0; j < n; ++j) w[j] = std::clamp((heights[j] - lo) / (hi - lo), 0.0, 1.0);
  return w;
}

std::vector<NodeParameters> HeadMotionPrior(const DeformationGraph& graph,
                                            const std::vector<NodeParameters>& last,
                                            const std::vector<NodeParameters>& predicted,
                                            const HeadMotion& head) {
  const int n = graph.num_nodes();
  if (n == 0 || static_cast<int>(last.size()) != n || static_cast<int>(predicted.size()) != n ||
      !head.motion) {
    return predicted;
  }
  std::vector<Eigen::Vector3d> moved(n);
  for (int j = 0; j < n; ++j) {
    moved[j] = graph.nodes()[j] + Eigen::Vector3d(last[j][9], last[j][10], last[j][11]);
  }
  const std::vector<double> weights = HeightWeights(moved, head.up);
  const Eigen::Matrix3d r = head.motion->linear();
  const Eigen::Vector3d t_head = head.motion->translation();
  std::vector<NodeParameters> out = predicted;
  for (int j = 0; j < n; ++j) {
    const double w = weights[j];
    if (w <= 0) continue;
    Eigen::Matrix3d a;
    for (int k = 0; k < 9; ++k) a(k / 3, k % 3) = last[j][k];
    const Eigen::Vector3d g = graph.nodes()[j];
    const Eigen::Vector3d t(last[j][9], last[j][10], last[j][11]);
    const Eigen::Matrix3d a_rigid = r * a;
    const Eigen::Vector3d t_rigid = r * (g + t) + t_head - g;
    for (int k = 0; k < 9; ++k) out[j][k] = (1 - w) * predicted[j][k] + w * a_rigid(k / 3, k % 3);
    for (int k = 0; k < 3; ++k) out[j][9 + k] = (1 - w) * predicted[j][9 + k] + w * t_rigid[k];
  }
  return out;
}

}  // namespace hair4d
