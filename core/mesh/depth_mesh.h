// Triangle mesh of one depth map on its pixel grid (ALGORITHM.md §7, one
// reference view).
//
// Each valid pixel is a vertex, back-projected to world coordinates (metres)
// through the depth map's camera (depth = z along the optical axis, pixel (x, y)
// the centre of column x, row y). Each 2×2 quad of pixels gives two triangles
// when all four corners are valid (split along the diagonal with the smaller
// depth difference) or one triangle when exactly three are. A triangle is left
// out when any of its edges crosses a depth jump:
//
//   |z1 − z2| > max(max_relative_jump · min(z1, z2), max_absolute_jump_m).
//
// Triangles are wound so their normal faces the camera; vertex normals are the
// area-weighted mean of the adjacent triangle normals, so they face the camera
// too. Vertices used by no triangle are dropped. Pure compute; the caller writes
// the PolyData (core/io/vtk_polydata.h).
//
// Point arrays of the result: "normal" (3 × float32, unit, world frame),
// "confidence" (float32, the depth map's), "vertex_id" (int32, the vertex's pixel
// index y · width + x in the reference view).
#pragma once

#include "core/io/vtk_polydata.h"
#include "core/stereo/depth_map.h"

namespace hair4d {

struct DepthMeshOptions {
  // Relative depth jump that cuts an edge, fraction of the nearer depth; > 0.
  double max_relative_jump = 0.02;
  // Absolute depth jump below which an edge is never cut, metres; >= 0.
  double max_absolute_jump_m = 0.0;
  // Drop edge-connected components with fewer triangles than this; >= 1 (1 keeps all).
  int min_component_triangles = 20;

  // Throws OptionsError naming the field, its value and the rule.
  void Validate() const;
};

struct DepthMeshSummary {
  int valid_pixels = 0;       // pixels with a depth
  int cut_edges = 0;          // grid edges between valid pixels cut by the jump test
  int dropped_triangles = 0;  // in components below min_component_triangles
  int vertices = 0;
  int triangles = 0;
};

PolyData DepthMapToMesh(const DepthMeshOptions& options, const DepthMap& depth,
                        DepthMeshSummary* summary = nullptr);

}  // namespace hair4d
