// Embedded deformation graph (Sumner, Schmid, Pauly, "Embedded Deformation for
// Shape Manipulation", SIGGRAPH 2007), as used for template fitting by Li,
// Adams, Guibas, Pauly ("Robust Single-View Geometry and Motion Reconstruction",
// SIGGRAPH Asia 2009) and ALGORITHM.md §7.
//
// Nodes g_j are spread over the surface about `node_spacing_m` apart. Each node
// carries an affine A_j (3×3) and a translation t_j; a vertex v moves to
//   v' = Σ_j w_j(v) [A_j (v − g_j) + g_j + t_j]
// over its `nodes_per_vertex` nearest nodes, with w_j = (1 − d_j/d_max)²
// normalised (d_max the distance to the next-nearest node). Metres throughout.
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

namespace hair4d {

struct DeformationGraphOptions {
  double node_spacing_m = 0.02;  // spacing of graph nodes, metres; > 0; docs/DEFAULTS.md
  int nodes_per_vertex = 4;      // nodes that influence each vertex; [1, 8]
  int node_neighbors = 6;        // graph edges per node for the smoothness term; [1, 16]

  // Throws OptionsError naming the field, value and rule.
  void Validate() const;
};

// Parameters of one node: A row-major (9) then t (3).
using NodeParameters = std::array<double, 12>;

class DeformationGraph {
 public:
  // Builds nodes on `vertices` (greedy Poisson-disk sampling in vertex order,
  // deterministic), vertex weights and node neighbourhoods.
  DeformationGraph(const std::vector<Eigen::Vector3d>& vertices,
                   const DeformationGraphOptions& options);

  int num_nodes() const { return static_cast<int>(nodes_.size()); }
  const std::vector<Eigen::Vector3d>& nodes() const { return nodes_; }
  // Node indices and weights of vertex v (weights sum to 1).
  const std::vector<int>& VertexNodes(int v) const { return vertex_nodes_[v]; }
  const std::vector<double>& VertexWeights(int v) const { return vertex_weights_[v]; }
  // Graph edges (j, k), j < k, each once.
  const std::vector<std::pair<int, int>>& edges() const { return edges_; }

  // Identity parameters for every node (A = I, t = 0).
  std::vector<NodeParameters> IdentityParameters() const;
  // Deformed position of vertex `v` of the rest vertices the graph was built on.
  Eigen::Vector3d Deform(int v, const std::vector<NodeParameters>& params) const;
  std::vector<Eigen::Vector3d> DeformAll(const std::vector<NodeParameters>& params) const;
  const std::vector<Eigen::Vector3d>& rest_vertices() const { return rest_; }

 private:
  std::vector<Eigen::Vector3d> rest_;
  std::vector<Eigen::Vector3d> nodes_;
  std::vector<std::vector<int>> vertex_nodes_;
  std::vector<std::vector<double>> vertex_weights_;
  std::vector<std::pair<int, int>> edges_;
};

// Deformation of one vertex by one node, templated for Ceres' Jets:
// out = A (v − g) + g + t.
template <typename T>
void ApplyNode(const T* params, const double* rest, const double* node, T* out) {
  const T d[3] = {T(rest[0] - node[0]), T(rest[1] - node[1]), T(rest[2] - node[2])};
  for (int r = 0; r < 3; ++r) {
    out[r] = params[3 * r] * d[0] + params[3 * r + 1] * d[1] + params[3 * r + 2] * d[2] +
             T(node[r]) + params[9 + r];
  }
}

}  // namespace hair4d
