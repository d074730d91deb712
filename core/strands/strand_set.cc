#include "core/strands/strand_set.h"

#include <Eigen/Geometry>
#include <cmath>
#include <set>

#include "core/util/error.h"

namespace hair4d {
namespace {

const PointArray& Require(const PointArray* array, const std::string& what, int components,
                          PointArray::Type type, size_t tuples, const std::string& source_name) {
  if (array == nullptr) throw FormatError(source_name, what + " is missing");
  if (array->components != components || array->type != type) {
    throw FormatError(source_name, what + " must be " + std::to_string(components) + " × " +
                                       (type == PointArray::Type::kInt32 ? "int32" : "float32"));
  }
  if (array->values.size() != tuples * static_cast<size_t>(components)) {
    throw FormatError(source_name, what + " has " + std::to_string(array->values.size()) +
                                       " values, expected " + std::to_string(tuples) + " × " +
                                       std::to_string(components));
  }
  return *array;
}

double RequireField(const PolyData& data, const std::string& name, const std::string& source_name) {
  for (const auto& [key, value] : data.field_values) {
    if (key == name) return value;
  }
  throw FormatError(source_name, "field value '" + name + "' is missing");
}

Eigen::Vector3f Vec(const std::vector<double>& values, size_t k) {
  return {static_cast<float>(values[3 * k]), static_cast<float>(values[3 * k + 1]),
          static_cast<float>(values[3 * k + 2])};
}

}  // namespace

double PolylineLength(const std::vector<Eigen::Vector3f>& points) {
  double length = 0;
  for (size_t k = 1; k < points.size(); ++k) length += (points[k] - points[k - 1]).norm();
  return length;
}

double Strand::LengthM() const { return PolylineLength(points); }

int StrandSet::NumActive() const {
  int n = 0;
  for (const Strand& strand : strands) n += strand.active ? 1 : 0;
  return n;
}

std::vector<Eigen::Vector3f> PolylineTangents(const std::vector<Eigen::Vector3f>& points) {
  const size_t n = points.size();
  std::vector<Eigen::Vector3f> tangents(n, Eigen::Vector3f::Zero());
  if (n < 2) return tangents;
  for (size_t k = 0; k < n; ++k) {
    const Eigen::Vector3f d = points[std::min(k + 1, n - 1)] - points[k == 0 ? 0 : k - 1];
    const float norm = d.norm();
    if (norm > 0) tangents[k] = d / norm;
  }
  return tangents;
}

void ValidateStrandSet(const StrandSet& set, const std::string& source_name) {
  std::set<int> ids;
  for (size_t s = 0; s < set.strands.size(); ++s) {
    const Strand& strand = set.strands[s];
    const std::string name = "strand " + std::to_string(strand.id);
    const size_t n = strand.points.size();
    if (n < 2) throw FormatError(source_name, name + " has fewer than 2 points");
    if (strand.directions.size() != n || strand.confidence.size() != n ||
        strand.velocity.size() != n) {
      throw FormatError(source_name, name + ": per-point arrays do not have one entry per point");
    }
    for (size_t k = 0; k < n; ++k) {
      if (!strand.points[k].allFinite() || !strand.directions[k].allFinite() ||
          !std::isfinite(strand.confidence[k]) || !strand.velocity[k].allFinite()) {
        throw FormatError(source_name, name + ": point " + std::to_string(k) + " is not finite");
      }
    }
    if (strand.id < 0 || strand.id >= set.next_id) {
      throw FormatError(source_name, name + ": id outside [0, next_strand_id " +
                                         std::to_string(set.next_id) + ")");
    }
    if (!ids.insert(strand.id).second) throw FormatError(source_name, name + " appears twice");
  }
}

PolyData StrandSetToPolyData(const StrandSet& set) {
  PolyData data;
  PointArray point_id{"strand_id", 1, PointArray::Type::kInt32, {}};
  PointArray direction{"direction", 3, PointArray::Type::kFloat32, {}};
  PointArray confidence{"confidence", 1, PointArray::Type::kFloat32, {}};
  PointArray velocity{"velocity", 3, PointArray::Type::kFloat32, {}};
  PointArray cell_id{"strand_id", 1, PointArray::Type::kInt32, {}};
  PointArray active{"active", 1, PointArray::Type::kInt32, {}};
  PointArray unsupported{"unsupported_frames", 1, PointArray::Type::kInt32, {}};
  for (const Strand& strand : set.strands) {
    std::vector<int> line;
    for (size_t k = 0; k < strand.points.size(); ++k) {
      line.push_back(static_cast<int>(data.points.size()));
      data.points.push_back(strand.points[k].cast<double>());
      point_id.values.push_back(strand.id);
      for (int c = 0; c < 3; ++c) {
        direction.values.push_back(strand.directions[k][c]);
        velocity.values.push_back(strand.velocity[k][c]);
      }
      confidence.values.push_back(strand.confidence[k]);
    }
    data.lines.push_back(std::move(line));
    cell_id.values.push_back(strand.id);
    active.values.push_back(strand.active ? 1 : 0);
    unsupported.values.push_back(strand.unsupported_frames);
  }
  data.point_arrays = {std::move(point_id), std::move(direction), std::move(confidence),
                       std::move(velocity)};
  data.cell_arrays = {std::move(cell_id), std::move(active), std::move(unsupported)};
  data.field_values = {
      {"frame", set.frame}, {"time_s", set.time_s}, {"next_strand_id", set.next_id}};
  return data;
}

StrandSet StrandSetFromPolyData(const PolyData& data, const std::string& source_name) {
  const size_t n = data.points.size();
  const size_t cells = data.NumCells();
  if (!data.triangles.empty() || data.vertices) {
    throw FormatError(source_name, "strands must be polylines only (no triangles or vertices)");
  }
  const auto& point_id = Require(data.FindArray("strand_id"), "point array 'strand_id'", 1,
                                 PointArray::Type::kInt32, n, source_name);
  const auto& direction = Require(data.FindArray("direction"), "point array 'direction'", 3,
                                  PointArray::Type::kFloat32, n, source_name);
  const auto& confidence = Require(data.FindArray("confidence"), "point array 'confidence'", 1,
                                   PointArray::Type::kFloat32, n, source_name);
  const auto& velocity = Require(data.FindArray("velocity"), "point array 'velocity'", 3,
                                 PointArray::Type::kFloat32, n, source_name);
  const auto& cell_id = Require(data.FindCellArray("strand_id"), "cell array 'strand_id'", 1,
                                PointArray::Type::kInt32, cells, source_name);
  const auto& active = Require(data.FindCellArray("active"), "cell array 'active'", 1,
                               PointArray::Type::kInt32, cells, source_name);
  const auto& unsupported =
      Require(data.FindCellArray("unsupported_frames"), "cell array 'unsupported_frames'", 1,
              PointArray::Type::kInt32, cells, source_name);
  StrandSet set;
  set.frame = static_cast<int>(RequireField(data, "frame", source_name));
  set.time_s = RequireField(data, "time_s", source_name);
  set.next_id = static_cast<int>(RequireField(data, "next_strand_id", source_name));
  for (size_t c = 0; c < data.lines.size(); ++c) {
    Strand strand;
    strand.id = static_cast<int>(cell_id.values[c]);
    strand.active = active.values[c] != 0;
    strand.unsupported_frames = static_cast<int>(unsupported.values[c]);
    for (int index : data.lines[c]) {
      const size_t k = static_cast<size_t>(index);
      if (static_cast<int>(point_id.values[k]) != strand.id) {
        throw FormatError(source_name, "point " + std::to_string(k) + " of strand " +
                                           std::to_string(strand.id) + " has strand_id " +
                                           std::to_string(static_cast<int>(point_id.values[k])));
      }
      strand.points.push_back(data.points[k].cast<float>());
      strand.directions.push_back(Vec(direction.values, k));
      strand.confidence.push_back(static_cast<float>(confidence.values[k]));
      strand.velocity.push_back(Vec(velocity.values, k));
    }
    set.strands.push_back(std::move(strand));
  }
  ValidateStrandSet(set, source_name);
  return set;
}

}  // namespace hair4d
