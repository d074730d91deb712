#include "pipeline/template_file.h"

#include <cstdint>
#include <cstdio>
#include <unordered_set>

#include "core/io/vtk_polydata.h"
#include "core/util/error.h"
#include "core/util/file_util.h"

namespace hair4d {
namespace fs = std::filesystem;

namespace {
constexpr double kTemplateFormat = 1;
}  // namespace

void WriteTemplateFile(const fs::path& path, const TemplateMesh& mesh, int frame) {
  PolyData data;
  data.points = mesh.vertices;
  data.triangles = mesh.triangles;
  PointArray ids{"vertex_id", 1, PointArray::Type::kInt32, {}};
  ids.values.assign(mesh.vertex_ids.begin(), mesh.vertex_ids.end());
  data.point_arrays = {ids};
  data.field_values = {{"frame", frame}, {"template_format", kTemplateFormat}};
  if (!path.parent_path().empty()) EnsureWritableDirectory(path.parent_path());
  WritePolyData(path, data);
}

TemplateFile ReadTemplateFile(const fs::path& path) {
  if (!fs::exists(path)) {
    throw IoError(path.string(), "no such template file (`hair4d template` writes one)");
  }
  const PolyData data = ReadPolyData(path);
  double format = 0, frame = 0;
  for (const auto& [name, value] : data.field_values) {
    if (name == "template_format") format = value;
    if (name == "frame") frame = value;
  }
  if (format != kTemplateFormat) {
    throw FormatError(path.string(), "not a hair4d template (field data template_format " +
                                         std::to_string(static_cast<int>(kTemplateFormat)) +
                                         " missing; `hair4d template` writes one)");
  }
  const PointArray* ids = data.FindArray("vertex_id");
  if (data.triangles.empty() || ids == nullptr || ids->components != 1 ||
      ids->values.size() != data.points.size()) {
    throw FormatError(path.string(), "template without triangles or one vertex_id per vertex");
  }
  TemplateFile file;
  file.frame = static_cast<int>(frame);
  TemplateMesh& mesh = file.mesh;
  mesh.vertices = data.points;
  mesh.triangles = data.triangles;
  std::unordered_set<int> seen;
  for (double id : ids->values) {
    mesh.vertex_ids.push_back(static_cast<int>(id));
    if (!seen.insert(mesh.vertex_ids.back()).second) {
      throw FormatError(path.string(),
                        "vertex_id " + std::to_string(mesh.vertex_ids.back()) + " appears twice");
    }
  }
  return file;
}

std::string FileDigest(const fs::path& path) {
  const std::string bytes = ReadFile(path);
  uint64_t hash = 14695981039346656037ull;
  for (unsigned char c : bytes) {
    hash ^= c;
    hash *= 1099511628211ull;
  }
  char hex[17];
  std::snprintf(hex, sizeof(hex), "%016llx", static_cast<unsigned long long>(hash));
  return hex;
}

}  // namespace hair4d
