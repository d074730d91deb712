#include "core/mesh/oriented_points.h"

#include <cassert>

#include "core/util/error.h"

namespace hair4d {
namespace {

const PointArray& RequireArray(const PolyData& data, const std::string& name, int components,
                               PointArray::Type type, const std::string& source_name) {
  const PointArray* array = data.FindArray(name);
  if (array == nullptr) throw FormatError(source_name, "point array '" + name + "' is missing");
  if (array->components != components) {
    throw FormatError(source_name, "point array '" + name + "' has " +
                                       std::to_string(array->components) +
                                       " components, expected " + std::to_string(components));
  }
  if (array->type != type) {
    throw FormatError(source_name, "point array '" + name + "' must be " +
                                       (type == PointArray::Type::kInt32 ? "int32" : "float32"));
  }
  // ReadPolyData and WritePolyData guarantee values.size() == points × components.
  return *array;
}

}  // namespace

PolyData OrientedPointsToPolyData(const OrientedPoints& points, int frame, double time_s) {
  PolyData data;
  data.vertices = true;
  PointArray direction{"direction", 3, PointArray::Type::kFloat32, {}};
  PointArray confidence{"confidence", 1, PointArray::Type::kFloat32, {}};
  PointArray view{"view", 1, PointArray::Type::kInt32, {}};
  const size_t n = points.positions.size();
  assert(points.directions.size() == n && points.confidence.size() == n && points.view.size() == n);
  data.points.reserve(n);
  direction.values.reserve(3 * n);
  confidence.values.reserve(n);
  view.values.reserve(n);
  for (size_t k = 0; k < n; ++k) {
    data.points.push_back(points.positions[k].cast<double>());
    for (int c = 0; c < 3; ++c) direction.values.push_back(points.directions[k][c]);
    confidence.values.push_back(points.confidence[k]);
    view.values.push_back(points.view[k]);
  }
  data.point_arrays = {std::move(direction), std::move(confidence), std::move(view)};
  data.field_values = {{"frame", frame}, {"time_s", time_s}};
  return data;
}

OrientedPoints OrientedPointsFromPolyData(const PolyData& data, const std::string& source_name) {
  const PointArray& direction =
      RequireArray(data, "direction", 3, PointArray::Type::kFloat32, source_name);
  const PointArray& confidence =
      RequireArray(data, "confidence", 1, PointArray::Type::kFloat32, source_name);
  const PointArray& view = RequireArray(data, "view", 1, PointArray::Type::kInt32, source_name);
  OrientedPoints points;
  const size_t n = data.points.size();
  if (direction.values.size() != 3 * n || confidence.values.size() != n ||
      view.values.size() != n) {
    throw FormatError(source_name, "point arrays do not have one entry per point");
  }
  points.positions.reserve(n);
  points.directions.reserve(n);
  points.confidence.reserve(n);
  points.view.reserve(n);
  for (size_t k = 0; k < n; ++k) {
    points.positions.push_back(data.points[k].cast<float>());
    points.directions.emplace_back(static_cast<float>(direction.values[3 * k]),
                                   static_cast<float>(direction.values[3 * k + 1]),
                                   static_cast<float>(direction.values[3 * k + 2]));
    points.confidence.push_back(static_cast<float>(confidence.values[k]));
    points.view.push_back(static_cast<int>(view.values[k]));
  }
  return points;
}

}  // namespace hair4d
