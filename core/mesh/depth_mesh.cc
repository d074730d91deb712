#include "core/mesh/depth_mesh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <vector>

#include "core/util/error.h"

namespace hair4d {
namespace {

int Find(std::vector<int>& parent, int i) {
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];
    i = parent[i];
  }
  return i;
}

}  // namespace

void DepthMeshOptions::Validate() const {
  if (!(max_relative_jump > 0.0)) {
    throw OptionsError("DepthMeshOptions.max_relative_jump",
                       std::to_string(max_relative_jump) + " must be > 0");
  }
  if (!(max_absolute_jump_m >= 0.0)) {
    throw OptionsError("DepthMeshOptions.max_absolute_jump_m",
                       std::to_string(max_absolute_jump_m) + " must be >= 0");
  }
  if (min_component_triangles < 1) {
    throw OptionsError("DepthMeshOptions.min_component_triangles",
                       std::to_string(min_component_triangles) + " must be >= 1");
  }
}

PolyData DepthMapToMesh(const DepthMeshOptions& options, const DepthMap& depth,
                        DepthMeshSummary* summary) {
  options.Validate();
  const int width = depth.width();
  const int height = depth.height();
  if (depth.depth_m.type() != CV_32F) {
    throw MismatchError("depth_m",
                        "type " + std::to_string(depth.depth_m.type()) + " is not CV_32F");
  }
  if (depth.camera.width != width || depth.camera.height != height) {
    throw MismatchError("camera " + depth.camera.name,
                        "size " + std::to_string(depth.camera.width) + "x" +
                            std::to_string(depth.camera.height) + " differs from the depth map's " +
                            std::to_string(width) + "x" + std::to_string(height));
  }
  const bool has_confidence = !depth.confidence.empty();
  if (has_confidence &&
      (depth.confidence.size() != depth.depth_m.size() || depth.confidence.type() != CV_32F)) {
    throw MismatchError("confidence", "must be CV_32F of the depth map's size");
  }

  DepthMeshSummary s;
  const size_t n = static_cast<size_t>(width) * height;
  std::vector<float> z(n);
  std::vector<Eigen::Vector3d> world(n);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const size_t p = static_cast<size_t>(y) * width + x;
      const float d = depth.depth_m.at<float>(y, x);
      z[p] = std::isfinite(d) && d > 0.0f ? d : std::numeric_limits<float>::quiet_NaN();
      if (std::isnan(z[p])) continue;
      world[p] = depth.camera.BackProject(Eigen::Vector2d(x, y), d);
      ++s.valid_pixels;
    }
  }
  auto valid = [&](size_t p) { return !std::isnan(z[p]); };
  auto joined = [&](size_t a, size_t b) {
    const double dz = std::abs(static_cast<double>(z[a]) - z[b]);
    return dz <=
           std::max(options.max_relative_jump * std::min(z[a], z[b]), options.max_absolute_jump_m);
  };
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const size_t p = static_cast<size_t>(y) * width + x;
      if (!valid(p)) continue;
      if (x + 1 < width && valid(p + 1) && !joined(p, p + 1)) ++s.cut_edges;
      if (y + 1 < height && valid(p + width) && !joined(p, p + width)) ++s.cut_edges;
    }
  }

  // Triangles on pixel indices, wound to face the camera.
  const Eigen::Vector3d centre = depth.camera.Center();
  std::vector<std::array<int, 3>> tris;
  auto emit = [&](size_t a, size_t b, size_t c) {
    if (!joined(a, b) || !joined(b, c) || !joined(c, a)) return;
    const Eigen::Vector3d normal = (world[b] - world[a]).cross(world[c] - world[a]);
    if (normal.squaredNorm() == 0.0) return;
    if (normal.dot(centre - world[a]) < 0.0) std::swap(b, c);
    tris.push_back({static_cast<int>(a), static_cast<int>(b), static_cast<int>(c)});
  };
  for (int y = 0; y + 1 < height; ++y) {
    for (int x = 0; x + 1 < width; ++x) {
      const size_t a = static_cast<size_t>(y) * width + x;  // top left
      const size_t b = a + 1;                               // top right
      const size_t c = a + width;                           // bottom left
      const size_t d = c + 1;                               // bottom right
      const int count = valid(a) + valid(b) + valid(c) + valid(d);
      if (count == 4) {
        if (std::abs(z[a] - z[d]) <= std::abs(z[b] - z[c])) {
          emit(a, b, d);
          emit(a, d, c);
        } else {
          emit(a, b, c);
          emit(b, d, c);
        }
      } else if (count == 3) {
        if (!valid(a)) emit(b, d, c);
        if (!valid(b)) emit(a, d, c);
        if (!valid(c)) emit(a, b, d);
        if (!valid(d)) emit(a, b, c);
      }
    }
  }

  // Components through shared vertices; small ones are dropped.
  std::vector<bool> keep(tris.size(), true);
  if (options.min_component_triangles > 1) {
    std::vector<int> parent(n);
    std::iota(parent.begin(), parent.end(), 0);
    for (const auto& t : tris) {
      const int r0 = Find(parent, t[0]);
      parent[Find(parent, t[1])] = r0;
      parent[Find(parent, t[2])] = r0;
    }
    std::vector<int> count(n, 0);
    for (const auto& t : tris) ++count[Find(parent, t[0])];
    for (size_t i = 0; i < tris.size(); ++i) {
      if (count[Find(parent, tris[i][0])] < options.min_component_triangles) {
        keep[i] = false;
        ++s.dropped_triangles;
      }
    }
  }

  // Compact to the vertices the kept triangles use.
  PolyData mesh;
  std::vector<int> vertex(n, -1);
  std::vector<Eigen::Vector3d> normal_sum;
  std::vector<int> pixel_of_vertex;
  for (size_t i = 0; i < tris.size(); ++i) {
    if (!keep[i]) continue;
    std::array<int, 3> t;
    for (int j = 0; j < 3; ++j) {
      const int p = tris[i][j];
      if (vertex[p] < 0) {
        vertex[p] = static_cast<int>(mesh.points.size());
        mesh.points.push_back(world[p]);
        normal_sum.push_back(Eigen::Vector3d::Zero());
        pixel_of_vertex.push_back(p);
      }
      t[j] = vertex[p];
    }
    const Eigen::Vector3d area_normal =
        (mesh.points[t[1]] - mesh.points[t[0]]).cross(mesh.points[t[2]] - mesh.points[t[0]]);
    for (int j = 0; j < 3; ++j) normal_sum[t[j]] += area_normal;
    mesh.triangles.push_back(t);
  }

  const size_t num_vertices = mesh.points.size();
  PointArray normals{"normal", 3, PointArray::Type::kFloat32, {}};
  PointArray confidence{"confidence", 1, PointArray::Type::kFloat32, {}};
  PointArray ids{"vertex_id", 1, PointArray::Type::kInt32, {}};
  normals.values.reserve(3 * num_vertices);
  confidence.values.reserve(num_vertices);
  ids.values.reserve(num_vertices);
  for (size_t v = 0; v < num_vertices; ++v) {
    const Eigen::Vector3d nv = normal_sum[v].normalized();
    normals.values.insert(normals.values.end(), {nv.x(), nv.y(), nv.z()});
    const int p = pixel_of_vertex[v];
    confidence.values.push_back(has_confidence ? depth.confidence.at<float>(p / width, p % width)
                                               : 1.0);
    ids.values.push_back(p);
  }
  mesh.point_arrays = {std::move(normals), std::move(confidence), std::move(ids)};

  s.vertices = static_cast<int>(num_vertices);
  s.triangles = static_cast<int>(mesh.triangles.size());
  if (summary) *summary = s;
  return mesh;
}

}  // namespace hair4d
