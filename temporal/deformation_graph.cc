#include "temporal/deformation_graph.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "core/geometry/nearest_neighbors.h"
#include "core/util/error.h"

namespace hair4d {

void DeformationGraphOptions::Validate() const {
  if (!(node_spacing_m > 0)) {
    throw OptionsError("DeformationGraphOptions.node_spacing_m",
                       std::to_string(node_spacing_m) + " must be > 0");
  }
  if (nodes_per_vertex < 1 || nodes_per_vertex > 8) {
    throw OptionsError("DeformationGraphOptions.nodes_per_vertex",
                       std::to_string(nodes_per_vertex) + " must be in [1, 8]");
  }
  if (node_neighbors < 1 || node_neighbors > 16) {
    throw OptionsError("DeformationGraphOptions.node_neighbors",
                       std::to_string(node_neighbors) + " must be in [1, 16]");
  }
}

namespace {

std::vector<Eigen::Vector3f> ToFloat(const std::vector<Eigen::Vector3d>& points) {
  std::vector<Eigen::Vector3f> out;
  out.reserve(points.size());
  for (const auto& p : points) out.push_back(p.cast<float>());
  return out;
}

}  // namespace

DeformationGraph::DeformationGraph(const std::vector<Eigen::Vector3d>& vertices,
                                   const DeformationGraphOptions& options)
    : rest_(vertices) {
  options.Validate();
  if (vertices.empty()) return;
  // Greedy Poisson-disk sampling: a vertex becomes a node unless a node lies
  // within the spacing. A voxel hash of the chosen nodes keeps it linear.
  const double cell = options.node_spacing_m;
  auto key = [cell](const Eigen::Vector3d& p) {
    return std::array<long, 3>{static_cast<long>(std::floor(p.x() / cell)),
                               static_cast<long>(std::floor(p.y() / cell)),
                               static_cast<long>(std::floor(p.z() / cell))};
  };
  std::map<std::array<long, 3>, std::vector<int>> grid;
  for (const Eigen::Vector3d& v : vertices) {
    const auto k = key(v);
    bool near = false;
    for (long dx = -1; dx <= 1 && !near; ++dx) {
      for (long dy = -1; dy <= 1 && !near; ++dy) {
        for (long dz = -1; dz <= 1 && !near; ++dz) {
          auto it = grid.find({k[0] + dx, k[1] + dy, k[2] + dz});
          if (it == grid.end()) continue;
          for (int n : it->second) {
            if ((nodes_[n] - v).norm() < options.node_spacing_m) {
              near = true;
              break;
            }
          }
        }
      }
    }
    if (!near) {
      grid[k].push_back(static_cast<int>(nodes_.size()));
      nodes_.push_back(v);
    }
  }

  const NearestNeighbors3d node_index(ToFloat(nodes_));
  const int per_vertex = std::min<int>(options.nodes_per_vertex, num_nodes());
  // One extra neighbour gives d_max for the weights.
  const int k_query = std::min<int>(per_vertex + 1, num_nodes());
  const auto nearest = node_index.KNearest(ToFloat(vertices), k_query);
  vertex_nodes_.resize(vertices.size());
  vertex_weights_.resize(vertices.size());
  for (size_t v = 0; v < vertices.size(); ++v) {
    const auto* nn = &nearest[v * k_query];
    const double d_max = k_query > per_vertex
                             ? std::max<double>(nn[k_query - 1].distance_m, 1e-9)
                             : std::max<double>(nn[k_query - 1].distance_m, 1e-9) * 1.5;
    double sum = 0;
    for (int i = 0; i < per_vertex; ++i) {
      const double w = std::pow(std::max(0.0, 1.0 - nn[i].distance_m / d_max), 2.0) + 1e-6;
      vertex_nodes_[v].push_back(nn[i].index);
      vertex_weights_[v].push_back(w);
      sum += w;
    }
    for (double& w : vertex_weights_[v]) w /= sum;
  }

  const int k_nodes = std::min<int>(options.node_neighbors + 1, num_nodes());
  const auto node_nn = node_index.KNearest(ToFloat(nodes_), k_nodes);
  std::set<std::pair<int, int>> edges;
  for (int j = 0; j < num_nodes(); ++j) {
    for (int i = 0; i < k_nodes; ++i) {
      const int k = node_nn[j * k_nodes + i].index;
      if (k != j && k >= 0) edges.insert({std::min(j, k), std::max(j, k)});
    }
  }
  edges_.assign(edges.begin(), edges.end());
}

std::vector<NodeParameters> DeformationGraph::IdentityParameters() const {
  NodeParameters identity{1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
  return std::vector<NodeParameters>(nodes_.size(), identity);
}

Eigen::Vector3d DeformationGraph::Deform(int v, const std::vector<NodeParameters>& params) const {
  Eigen::Vector3d out = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < vertex_nodes_[v].size(); ++i) {
    const int j = vertex_nodes_[v][i];
    double moved[3];
    ApplyNode(params[j].data(), rest_[v].data(), nodes_[j].data(), moved);
    out += vertex_weights_[v][i] * Eigen::Vector3d(moved[0], moved[1], moved[2]);
  }
  return out;
}

std::vector<Eigen::Vector3d> DeformationGraph::DeformAll(
    const std::vector<NodeParameters>& params) const {
  std::vector<Eigen::Vector3d> out(rest_.size());
  for (size_t v = 0; v < rest_.size(); ++v) out[v] = Deform(static_cast<int>(v), params);
  return out;
}

}  // namespace hair4d
