// The tracking template as a file, so that runs over different frame ranges of one take (the
// chunks of workflow/Snakefile) track the same vertices, triangles and ids: `hair4d template`
// writes it, `hair4d run --template` and `hair4d track --template` read it. VTK XML PolyData:
// points (float32, metres, world frame), triangles, point data vertex_id (int32); field data
// frame (the frame it was built on) and template_format (1). docs/FORMATS.md.
#pragma once

#include <filesystem>
#include <string>

#include "temporal/template_mesh.h"

namespace hair4d {

struct TemplateFile {
  TemplateMesh mesh;
  int frame = 0;  // the frame it was built on
};

// Writes atomically; IoError naming `path` when it cannot.
void WriteTemplateFile(const std::filesystem::path& path, const TemplateMesh& mesh, int frame);
// IoError naming `path` when missing; FormatError naming it when it is not a template file
// (no triangles, no vertex_id array, repeated ids, another template_format).
TemplateFile ReadTemplateFile(const std::filesystem::path& path);
// 16 hex digits (64-bit FNV-1a) of the file's bytes: run.json records it, so that a resume or
// a merge can tell two templates apart. IoError naming `path` when it cannot be read.
std::string FileDigest(const std::filesystem::path& path);

}  // namespace hair4d
