// The tracked template (ALGORITHM.md §8.2): a triangle mesh over the hair region
// whose topology never changes, so vertex i is the same piece of hair in every
// frame. Built from a per-frame surface (the depth-map mesh of a key-frame),
// cleaned and remeshed to near-uniform edges by vertex clustering (Rossignac and
// Borrel 1993): vertices falling in one cell of a `edge_m` grid merge into their
// mean, triangles are re-indexed, degenerate and duplicate ones dropped, and
// connected components below a size are removed. Metres; compute only.
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

namespace hair4d {

struct TemplateMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<int, 3>> triangles;
  std::vector<int> vertex_ids;  // stable ids, carried across key-frames
};

struct TemplateOptions {
  double edge_m = 0.002;            // target edge length (clustering cell), metres; > 0
  int min_component_vertices = 30;  // drop smaller connected components; >= 1

  // Throws OptionsError naming the field, value and rule.
  void Validate() const;
};

struct TemplateSummary {
  int input_vertices = 0;
  int input_triangles = 0;
  int dropped_components = 0;
  double median_edge_m = 0.0;  // of the result
};

// Remeshes the surface (`vertices`, `triangles`) into a template with ids 0..n-1.
TemplateMesh BuildTemplate(const std::vector<Eigen::Vector3d>& vertices,
                           const std::vector<std::array<int, 3>>& triangles,
                           const TemplateOptions& options, TemplateSummary* summary = nullptr);

// Edge lengths of a mesh (each undirected edge once).
std::vector<double> EdgeLengths(const std::vector<Eigen::Vector3d>& vertices,
                                const std::vector<std::array<int, 3>>& triangles);

}  // namespace hair4d
