#include "temporal/template_mesh.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <set>
#include <unordered_map>

#include "core/util/error.h"
#include "core/util/statistics.h"

namespace hair4d {

void TemplateOptions::Validate() const {
  if (!(edge_m > 0)) {
    throw OptionsError("TemplateOptions.edge_m", std::to_string(edge_m) + " must be > 0");
  }
  if (min_component_vertices < 1) {
    throw OptionsError("TemplateOptions.min_component_vertices",
                       std::to_string(min_component_vertices) + " must be >= 1");
  }
}

std::vector<double> EdgeLengths(const std::vector<Eigen::Vector3d>& vertices,
                                const std::vector<std::array<int, 3>>& triangles) {
  std::set<std::pair<int, int>> edges;
  for (const auto& t : triangles) {
    for (int e = 0; e < 3; ++e) {
      const int a = t[e], b = t[(e + 1) % 3];
      edges.insert({std::min(a, b), std::max(a, b)});
    }
  }
  std::vector<double> lengths;
  lengths.reserve(edges.size());
  for (const auto& [a, b] : edges) lengths.push_back((vertices[a] - vertices[b]).norm());
  return lengths;
}

namespace {

int Find(std::vector<int>& parent, int i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

}  // namespace

TemplateMesh BuildTemplate(const std::vector<Eigen::Vector3d>& vertices,
                           const std::vector<std::array<int, 3>>& triangles,
                           const TemplateOptions& options, TemplateSummary* summary) {
  options.Validate();
  TemplateSummary local;
  local.input_vertices = static_cast<int>(vertices.size());
  local.input_triangles = static_cast<int>(triangles.size());

  // 1. Vertex clustering on a grid of cell edge_m. Only vertices used by a
  //    triangle take part.
  std::vector<char> used(vertices.size(), 0);
  for (const auto& t : triangles) {
    for (int i : t) used[i] = 1;
  }
  std::map<std::array<long, 3>, int> cell_of;
  std::vector<Eigen::Vector3d> sums;
  std::vector<int> counts;
  std::vector<int> cluster(vertices.size(), -1);
  for (size_t v = 0; v < vertices.size(); ++v) {
    if (!used[v]) continue;
    const std::array<long, 3> key = {
        static_cast<long>(std::floor(vertices[v].x() / options.edge_m)),
        static_cast<long>(std::floor(vertices[v].y() / options.edge_m)),
        static_cast<long>(std::floor(vertices[v].z() / options.edge_m))};
    auto [it, inserted] = cell_of.emplace(key, static_cast<int>(sums.size()));
    if (inserted) {
      sums.push_back(Eigen::Vector3d::Zero());
      counts.push_back(0);
    }
    cluster[v] = it->second;
    sums[it->second] += vertices[v];
    counts[it->second] += 1;
  }

  // 2. Re-index triangles, dropping degenerate and duplicate ones.
  std::set<std::array<int, 3>> seen;
  std::vector<std::array<int, 3>> clustered;
  for (const auto& t : triangles) {
    const std::array<int, 3> c = {cluster[t[0]], cluster[t[1]], cluster[t[2]]};
    if (c[0] == c[1] || c[1] == c[2] || c[0] == c[2]) continue;
    std::array<int, 3> key = c;
    std::sort(key.begin(), key.end());
    if (!seen.insert(key).second) continue;
    clustered.push_back(c);
  }

  // 3. Connected components; drop small ones.
  const int n = static_cast<int>(sums.size());
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  for (const auto& t : clustered) {
    parent[Find(parent, t[1])] = Find(parent, t[0]);
    parent[Find(parent, t[2])] = Find(parent, t[0]);
  }
  std::unordered_map<int, int> component_size;
  std::vector<char> in_triangle(n, 0);
  for (const auto& t : clustered) {
    for (int i : t) in_triangle[i] = 1;
  }
  for (int i = 0; i < n; ++i) {
    if (in_triangle[i]) component_size[Find(parent, i)] += 1;
  }
  for (const auto& [root, size] : component_size) {
    if (size < options.min_component_vertices) ++local.dropped_components;
  }

  // 4. Compact the kept vertices, ids in order.
  TemplateMesh mesh;
  std::vector<int> new_index(n, -1);
  for (int i = 0; i < n; ++i) {
    if (!in_triangle[i] || component_size[Find(parent, i)] < options.min_component_vertices)
      continue;
    new_index[i] = static_cast<int>(mesh.vertices.size());
    mesh.vertices.push_back(sums[i] / counts[i]);
    mesh.vertex_ids.push_back(new_index[i]);
  }
  for (const auto& t : clustered) {
    if (new_index[t[0]] < 0) continue;
    mesh.triangles.push_back({new_index[t[0]], new_index[t[1]], new_index[t[2]]});
  }
  std::vector<double> lengths = EdgeLengths(mesh.vertices, mesh.triangles);
  if (!lengths.empty()) local.median_edge_m = Quantile(lengths, 0.5);
  if (summary != nullptr) *summary = local;
  return mesh;
}

}  // namespace hair4d
