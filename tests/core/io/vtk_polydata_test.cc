#include "core/io/vtk_polydata.h"

#include <gtest/gtest.h>
#include <vtkCell.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkDataArray.h>
#include <vtkFieldData.h>
#include <vtkFloatArray.h>
#include <vtkIdList.h>
#include <vtkIntArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkXMLPolyDataReader.h>
#include <vtkXMLPolyDataWriter.h>

#include <algorithm>
#include <functional>
#include <random>

#include "core/util/error.h"
#include "core/util/file_util.h"
#include "tests/support/full_disk.h"
#include "tests/support/temp_dir.h"

namespace hair4d {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

constexpr double kFloat32Tolerance = 1e-6;  // relative; points and float arrays are float32

std::string ThrownMessage(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no exception)";
}

// Two triangles and two strands with point data and field data.
PolyData SampleData() {
  PolyData data;
  data.points = {{0, 0, 0.5},      {0.1, 0, 0.5},    {0.1, 0.1, 0.5},
                 {0, 0.1, 0.5},    {0.2, 0.2, 0.6},  {0.25, 0.3, 0.6},
                 {0.3, 0.4, 0.61}, {-0.1, 0.2, 0.7}, {-0.12, 0.3, 0.71}};
  data.triangles = {{0, 1, 2}, {0, 2, 3}};
  data.lines = {{4, 5, 6}, {7, 8}};
  PointArray ids{"vertex_id", 1, PointArray::Type::kInt32, {}};
  PointArray normals{"normal", 3, PointArray::Type::kFloat32, {}};
  PointArray confidence{"confidence", 1, PointArray::Type::kFloat32, {}};
  for (size_t i = 0; i < data.points.size(); ++i) {
    ids.values.push_back(static_cast<double>(1000 + i));
    normals.values.insert(normals.values.end(), {0.0, 0.0, -1.0});
    confidence.values.push_back(0.125 * static_cast<double>(i % 8));
  }
  data.point_arrays = {ids, normals, confidence};
  data.field_values = {{"frame", 12}, {"time_s", 0.12}, {"key_frame", 1}};
  return data;
}

PolyData RandomCloud(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  PolyData data;
  for (int i = 0; i < n; ++i) data.points.emplace_back(u(rng), u(rng), u(rng));
  return data;
}

void ExpectSameArrays(const std::vector<PointArray>& a, const std::vector<PointArray>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (const PointArray& array : a) {
    const auto other =
        std::find_if(b.begin(), b.end(), [&](const PointArray& x) { return x.name == array.name; });
    ASSERT_NE(other, b.end()) << array.name;
    EXPECT_EQ(other->type, array.type) << array.name;
    EXPECT_EQ(other->components, array.components) << array.name;
    ASSERT_EQ(other->values.size(), array.values.size()) << array.name;
    for (size_t i = 0; i < array.values.size(); ++i) {
      EXPECT_NEAR(other->values[i], array.values[i], kFloat32Tolerance) << array.name << i;
    }
  }
}

void ExpectSamePolyData(const PolyData& a, const PolyData& b) {
  ASSERT_EQ(a.points.size(), b.points.size());
  for (size_t i = 0; i < a.points.size(); ++i) {
    EXPECT_TRUE(a.points[i].isApprox(b.points[i], kFloat32Tolerance) ||
                (a.points[i] - b.points[i]).norm() < kFloat32Tolerance)
        << i << ": " << a.points[i].transpose() << " vs " << b.points[i].transpose();
  }
  EXPECT_EQ(a.triangles, b.triangles);
  EXPECT_EQ(a.lines, b.lines);
  ExpectSameArrays(a.point_arrays, b.point_arrays);
  ExpectSameArrays(a.cell_arrays, b.cell_arrays);
  EXPECT_EQ(a.field_values, b.field_values);
}

TEST(VtkPolyData, RoundTripPointsTrianglesLinesArraysAndFieldData) {
  TempDir dir;
  const PolyData data = SampleData();
  WritePolyData(dir / "mesh.vtp", data);
  ExpectSamePolyData(data, ReadPolyData(dir / "mesh.vtp"));
}

TEST(VtkPolyData, FileIsBinaryAppendedZlibAndReadableByVtk) {
  TempDir dir;
  const PolyData data = SampleData();
  const fs::path path = dir / "mesh.vtp";
  WritePolyData(path, data);
  const std::string bytes = ReadFile(path);
  EXPECT_NE(bytes.find("type=\"PolyData\""), std::string::npos);
  EXPECT_NE(bytes.find("compressor=\"vtkZLibDataCompressor\""), std::string::npos);
  EXPECT_NE(bytes.find("format=\"appended\""), std::string::npos);
  EXPECT_NE(bytes.find("<AppendedData encoding=\"raw\">"), std::string::npos);

  vtkNew<vtkXMLPolyDataReader> reader;
  reader->SetFileName(path.c_str());
  reader->Update();
  vtkPolyData* poly = reader->GetOutput();
  ASSERT_EQ(poly->GetNumberOfPoints(), 9);
  EXPECT_EQ(poly->GetPoints()->GetDataType(), VTK_FLOAT);
  double p[3];
  poly->GetPoint(6, p);
  EXPECT_NEAR(p[0], 0.3, kFloat32Tolerance);
  EXPECT_NEAR(p[2], 0.61, kFloat32Tolerance);
  EXPECT_EQ(poly->GetNumberOfPolys(), 2);
  EXPECT_EQ(poly->GetNumberOfLines(), 2);
  vtkNew<vtkIdList> ids;
  poly->GetPolys()->GetCellAtId(1, ids);
  ASSERT_EQ(ids->GetNumberOfIds(), 3);
  EXPECT_EQ(ids->GetId(2), 3);
  poly->GetLines()->GetCellAtId(0, ids);
  ASSERT_EQ(ids->GetNumberOfIds(), 3);
  EXPECT_EQ(ids->GetId(2), 6);

  auto* vertex_id = vtkIntArray::SafeDownCast(poly->GetPointData()->GetArray("vertex_id"));
  ASSERT_NE(vertex_id, nullptr);
  EXPECT_EQ(vertex_id->GetValue(4), 1004);
  auto* normal = vtkFloatArray::SafeDownCast(poly->GetPointData()->GetArray("normal"));
  ASSERT_NE(normal, nullptr);
  EXPECT_EQ(normal->GetNumberOfComponents(), 3);
  EXPECT_EQ(normal->GetComponent(3, 2), -1.0f);
  vtkDataArray* time_s = poly->GetFieldData()->GetArray("time_s");
  ASSERT_NE(time_s, nullptr);
  EXPECT_EQ(time_s->GetDataType(), VTK_DOUBLE);
  EXPECT_EQ(time_s->GetNumberOfTuples(), 1);
  EXPECT_EQ(time_s->GetComponent(0, 0), 0.12);
}

TEST(VtkPolyData, ReadsFileWrittenByVtkItself) {
  TempDir dir;
  vtkNew<vtkPolyData> poly;
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  points->InsertNextPoint(0, 0, 0);
  points->InsertNextPoint(1, 0, 0);
  points->InsertNextPoint(0, 1, 0);
  poly->SetPoints(points);
  vtkNew<vtkCellArray> polys;
  const vtkIdType tri[3] = {0, 1, 2};
  polys->InsertNextCell(3, tri);
  poly->SetPolys(polys);
  vtkNew<vtkXMLPolyDataWriter> writer;
  writer->SetFileName((dir / "vtk.vtp").c_str());
  writer->SetInputData(poly);
  writer->SetDataModeToAscii();
  ASSERT_EQ(writer->Write(), 1);
  const PolyData data = ReadPolyData(dir / "vtk.vtp");
  ASSERT_EQ(data.points.size(), 3u);
  EXPECT_EQ(data.points[2], Eigen::Vector3d(0, 1, 0));
  ASSERT_EQ(data.triangles.size(), 1u);
  EXPECT_EQ(data.triangles[0], (std::array<int, 3>{0, 1, 2}));
}

TEST(VtkPolyData, PointCloudWithVerticesHasOneVertexCellPerPointForVtk) {
  TempDir dir;
  PolyData data = RandomCloud(7, 3);
  data.vertices = true;
  data.point_arrays = {{"confidence", 1, PointArray::Type::kFloat32, {0, 1, 2, 3, 4, 5, 6}}};
  const fs::path path = dir / "cloud.vtp";
  WritePolyData(path, data);

  vtkNew<vtkXMLPolyDataReader> reader;
  reader->SetFileName(path.c_str());
  reader->Update();
  vtkPolyData* poly = reader->GetOutput();
  ASSERT_EQ(poly->GetNumberOfPoints(), 7);
  ASSERT_EQ(poly->GetNumberOfVerts(), 7);
  EXPECT_EQ(poly->GetNumberOfCells(), 7);
  vtkNew<vtkIdList> ids;
  for (vtkIdType c = 0; c < 7; ++c) {
    poly->GetVerts()->GetCellAtId(c, ids);
    ASSERT_EQ(ids->GetNumberOfIds(), 1);
    EXPECT_EQ(ids->GetId(0), c);
  }

  const PolyData back = ReadPolyData(path);
  EXPECT_TRUE(back.vertices);
  ExpectSamePolyData(data, back);
}

// Cell data of lines then triangles, in VTK's cell order (lines before polygons).
TEST(VtkPolyData, CellArraysRoundTripInVtkCellOrder) {
  TempDir dir;
  PolyData data = SampleData();
  data.cell_arrays = {{"strand_id", 1, PointArray::Type::kInt32, {7, 9, -1, -2}},
                      {"weight", 2, PointArray::Type::kFloat32, {0.5, 1, 1.5, 2, 2.5, 3, 3.5, 4}}};
  const fs::path path = dir / "cells.vtp";
  WritePolyData(path, data);
  ExpectSamePolyData(data, ReadPolyData(path));

  vtkNew<vtkXMLPolyDataReader> reader;
  reader->SetFileName(path.c_str());
  reader->Update();
  vtkPolyData* poly = reader->GetOutput();
  vtkDataArray* ids = poly->GetCellData()->GetArray("strand_id");
  ASSERT_NE(ids, nullptr);
  ASSERT_EQ(ids->GetNumberOfTuples(), 4);
  // Cell 0 is the first line (3 points), cell 2 the first triangle.
  EXPECT_EQ(poly->GetCell(0)->GetNumberOfPoints(), 3);
  EXPECT_EQ(ids->GetComponent(0, 0), 7);
  EXPECT_EQ(poly->GetCell(2)->GetNumberOfPoints(), 3);
  EXPECT_EQ(poly->GetCellType(2), VTK_TRIANGLE);
  EXPECT_EQ(ids->GetComponent(2, 0), -1);
}

TEST(VtkPolyData, CellArrayOfTheWrongLengthIsRejected) {
  TempDir dir;
  PolyData data = SampleData();
  data.cell_arrays = {{"strand_id", 1, PointArray::Type::kInt32, {7, 9, 1}}};
  EXPECT_NE(ThrownMessage([&] {
              WritePolyData(dir / "bad.vtp", data);
            }).find("cell array 'strand_id' has 3 values, expected 4 cells"),
            std::string::npos);
}

TEST(VtkPolyData, NoVertexCellsUnlessAsked) {
  TempDir dir;
  const fs::path path = dir / "cloud.vtp";
  WritePolyData(path, RandomCloud(5, 4));
  vtkNew<vtkXMLPolyDataReader> reader;
  reader->SetFileName(path.c_str());
  reader->Update();
  EXPECT_EQ(reader->GetOutput()->GetNumberOfVerts(), 0);
  EXPECT_FALSE(ReadPolyData(path).vertices);
}

TEST(VtkPolyData, EmptyPolyDataRoundTrips) {
  TempDir dir;
  WritePolyData(dir / "empty.vtp", PolyData{});
  const PolyData back = ReadPolyData(dir / "empty.vtp");
  EXPECT_TRUE(back.points.empty());
  EXPECT_TRUE(back.triangles.empty());
  EXPECT_TRUE(back.lines.empty());
}

TEST(VtkPolyData, MissingFileIsIoError) {
  TempDir dir;
  const fs::path path = dir / "none.vtp";
  EXPECT_THROW(ReadPolyData(path), IoError);
  EXPECT_EQ(ThrownMessage([&] { ReadPolyData(path); }), path.string() + ": file does not exist");
}

TEST(VtkPolyData, GarbageFileIsFormatErrorNamingFile) {
  TempDir dir;
  const fs::path path = dir / "garbage.vtp";
  WriteFileAtomically(path, "this is not xml at all");
  EXPECT_THROW(ReadPolyData(path), FormatError);
  EXPECT_EQ(ThrownMessage([&] { ReadPolyData(path); }),
            path.string() + ": not a VTK XML PolyData (.vtp) file");
}

TEST(VtkPolyData, TruncatedFileIsFormatErrorNamingFile) {
  TempDir dir;
  const fs::path full = dir / "full.vtp";
  WritePolyData(full, RandomCloud(2000, 3));
  const std::string bytes = ReadFile(full);
  const fs::path cut = dir / "cut.vtp";
  WriteFileAtomically(cut, bytes.substr(0, bytes.size() * 2 / 3));
  try {
    ReadPolyData(cut);
    FAIL() << "a truncated .vtp was read without error";
  } catch (const FormatError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(cut.string() + ": ", 0), 0u) << e.what();
  }
}

TEST(VtkPolyData, WriteRejectsInconsistentDataWithMessages) {
  TempDir dir;
  const fs::path path = dir / "bad.vtp";
  const std::string p = path.string() + ": ";

  PolyData data = SampleData();
  data.triangles.push_back({0, 1, 9});
  EXPECT_EQ(ThrownMessage([&] { WritePolyData(path, data); }),
            p + "triangle 2 refers to point 9 of 9");

  data = SampleData();
  data.lines.push_back({3});
  EXPECT_EQ(ThrownMessage([&] { WritePolyData(path, data); }),
            p + "line 2 has fewer than 2 points");

  data = SampleData();
  data.point_arrays[1].values.pop_back();
  EXPECT_EQ(ThrownMessage([&] { WritePolyData(path, data); }),
            p + "point array 'normal' has 26 values, expected 9 points x 3 components");

  data = SampleData();
  data.point_arrays[0].values[0] = 0.5;
  EXPECT_EQ(ThrownMessage([&] { WritePolyData(path, data); }),
            p + "point array 'vertex_id' is int32 but holds value 0.5");

  data = SampleData();
  data.point_arrays.push_back(data.point_arrays[2]);
  EXPECT_EQ(ThrownMessage([&] { WritePolyData(path, data); }),
            p + "duplicate point array 'confidence'");

  data = SampleData();
  data.points[4].y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(ThrownMessage([&] { WritePolyData(path, data); }), p + "point 4 is not finite");

  data = SampleData();
  data.field_values.push_back({"frame", 3});
  EXPECT_EQ(ThrownMessage([&] { WritePolyData(path, data); }), p + "duplicate field value 'frame'");
  EXPECT_FALSE(fs::exists(path));
}

TEST(VtkPolyData, UnwritableFolderIsIoErrorNamingFolder) {
  TempDir dir;
  // A regular file where the parent folder should be: unwritable even for root.
  WriteFileAtomically(dir / "not_a_folder", "x");
  const fs::path path = dir / "not_a_folder" / "mesh.vtp";
  try {
    WritePolyData(path, SampleData());
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "not_a_folder").string()), std::string::npos)
        << e.what();
  }
}

TEST(VtkPolyData, FullDiskIsIoErrorNamingFileAndKeepsOldFile) {
  TempDir dir;
  testing::FullDisk disk(dir / "disk", 64 * 1024);
  if (!disk.mounted()) GTEST_SKIP() << disk.reason();
  const fs::path path = disk.path() / "mesh.vtp";
  WritePolyData(path, SampleData());
  const std::string before = ReadFile(path);

  // Random float32 points hardly compress: about 240 kB, more than the disk holds.
  try {
    WritePolyData(path, RandomCloud(20000, 5));
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path.string() + ": ", 0), 0u) << e.what();
  }
  EXPECT_EQ(ReadFile(path), before);
  EXPECT_EQ(RemoveTemporaryLeftovers(disk.path()), 0);
}

TEST(VtkPolyData, PvdRoundTripKeepsTimesExactly) {
  TempDir dir;
  std::vector<PvdEntry> entries;
  for (int k = 0; k < 5; ++k) {
    entries.push_back({k / 100.0 + 0.0012345678901234, "hair_" + FrameFileName(k, ".vtp")});
  }
  entries.push_back({1.0 / 3.0, "odd & \"named\" <file>.vtp"});
  const fs::path path = dir / "sequence" / "hair.pvd";
  WritePvd(path, entries);
  const std::vector<PvdEntry> back = ReadPvd(path);
  ASSERT_EQ(back.size(), entries.size());
  for (size_t i = 0; i < entries.size(); ++i) {
    EXPECT_EQ(back[i].time_s, entries[i].time_s) << i;
    EXPECT_EQ(back[i].file, entries[i].file) << i;
  }
  const std::string text = ReadFile(path);
  EXPECT_NE(text.find("<VTKFile type=\"Collection\""), std::string::npos);
  EXPECT_NE(text.find("timestep=\"0.0012345678901234\""), std::string::npos) << text;
  EXPECT_NE(text.find("file=\"hair_000000.vtp\""), std::string::npos) << text;
}

TEST(VtkPolyData, PvdBadInputsGiveMessages) {
  TempDir dir;
  const fs::path path = dir / "bad.pvd";
  const std::string p = path.string() + ": ";
  EXPECT_THROW(ReadPvd(path), IoError);

  WriteFileAtomically(path, "<VTKFile type=\"Collection\"><Collection>");
  EXPECT_EQ(ThrownMessage([&] { ReadPvd(path); }).rfind(p + "malformed XML", 0), 0u);

  WriteFileAtomically(path, "<VTKFile type=\"PolyData\"></VTKFile>");
  EXPECT_EQ(ThrownMessage([&] { ReadPvd(path); }),
            p + "not a ParaView collection (<VTKFile type=\"Collection\">)");

  WriteFileAtomically(path,
                      "<VTKFile type=\"Collection\"><Collection>"
                      "<DataSet timestep=\"0.1\"/></Collection></VTKFile>");
  EXPECT_EQ(ThrownMessage([&] { ReadPvd(path); }), p + "<DataSet> #0 has no 'file' attribute");

  WriteFileAtomically(path,
                      "<VTKFile type=\"Collection\"><Collection>"
                      "<DataSet timestep=\"0.1\" file=\"a.vtp\"/>"
                      "<DataSet timestep=\"soon\" file=\"b.vtp\"/></Collection></VTKFile>");
  EXPECT_EQ(ThrownMessage([&] { ReadPvd(path); }),
            p + "<DataSet> #1: 'timestep' is not a finite number (got 'soon')");

  EXPECT_EQ(ThrownMessage([&] {
              WritePvd(dir / "nan.pvd", {{std::numeric_limits<double>::quiet_NaN(), "a.vtp"}});
            }),
            (dir / "nan.pvd").string() + ": time of 'a.vtp' is not finite");
}

}  // namespace
}  // namespace hair4d
