// VTK XML PolyData (.vtp) and ParaView collection (.pvd) files, written with
// VTK's own XML writers (binary, zlib-compressed, appended) and read back with
// VTK's readers. VTK itself stays inside core/io/vtk_*.cc.
//
// .vtp: points (float32), triangles and/or polylines, optionally one vertex cell per
//       point (ParaView and VTK draw only cells, so a point cloud needs them),
//       point-data arrays, field data (one float64 vtkDoubleArray with one tuple per value).
//       The XML is encoded in memory by vtkXMLPolyDataWriter and published with
//       WriteFileAtomically, so short writes (full disk) are always reported.
// .pvd: <VTKFile type="Collection"> with one <DataSet timestep="t_s" file="..."/>
//       per frame; timestep is the frame time in seconds; file paths are
//       relative to the .pvd.
#pragma once

#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace hair4d {

// A point-data array: `components` values per point, stored as float32 or int32.
struct PointArray {
  enum class Type { kFloat32, kInt32 };
  std::string name;
  int components = 1;
  Type type = Type::kFloat32;
  std::vector<double> values;  // size = points * components
};

struct PolyData {
  std::vector<Eigen::Vector3d> points;        // metres, world frame
  std::vector<std::array<int, 3>> triangles;  // point indices
  std::vector<std::vector<int>> lines;        // polylines (strands), point indices
  // Write one vertex cell per point (point clouds). Read: true when the file has vertex
  // cells (which are otherwise ignored).
  bool vertices = false;
  std::vector<PointArray> point_arrays;
  // Cell-data arrays (same layout as point arrays), one tuple per cell in VTK's cell order:
  // vertex cells first, then lines, then triangles.
  std::vector<PointArray> cell_arrays;
  // Field data: named scalars such as frame index, time_s, key_frame flag.
  std::vector<std::pair<std::string, double>> field_values;

  const PointArray* FindArray(const std::string& name) const;
  const PointArray* FindCellArray(const std::string& name) const;
  // Number of cells: vertex cells (one per point when `vertices`), lines, triangles.
  size_t NumCells() const;
};

// Writes atomically. Throws FormatError naming `path` for data that cannot be
// stored (index out of range, array of the wrong length, non-integral int32
// values, duplicate names, non-finite points, lines of fewer than 2 points) and
// IoError naming `path` if the file cannot be written (unwritable folder, full disk).
void WritePolyData(const std::filesystem::path& path, const PolyData& data);
// Throws IoError (missing) or FormatError (not a readable .vtp, polygons that
// are not triangles, strips). Float arrays (float32 or float64) read as
// kFloat32, integer arrays as kInt32; vertex cells are ignored (all points are kept) but
// for setting `vertices`.
PolyData ReadPolyData(const std::filesystem::path& path);

struct PvdEntry {
  double time_s = 0.0;
  std::string file;  // relative to the .pvd
};
// Writes atomically; times with full double precision. FormatError for a
// non-finite time or an empty file name, IoError if it cannot be written.
void WritePvd(const std::filesystem::path& path, const std::vector<PvdEntry>& entries);
// Entries in file order. IoError if missing, FormatError if not a collection or
// a <DataSet> lacks a file or a numeric timestep.
std::vector<PvdEntry> ReadPvd(const std::filesystem::path& path);

}  // namespace hair4d
