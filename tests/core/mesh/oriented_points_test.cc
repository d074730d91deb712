#include "core/mesh/oriented_points.h"

#include <gtest/gtest.h>

#include <string>

#include "core/util/error.h"
#include "tests/support/temp_dir.h"
#include "tests/support/thrown.h"

namespace hair4d {
namespace {

using testing::TempDir;
using testing::Thrown;

OrientedPoints SamplePoints() {
  OrientedPoints points;
  points.positions = {{0.1f, -0.2f, 0.6f}, {0.125f, 0.25f, 0.71f}, {-0.3f, 0.05f, 0.9f}};
  points.directions = {{1, 0, 0}, {0, 0.6f, 0.8f}, {-0.48f, 0.6f, 0.64f}};
  points.confidence = {0.25f, 1.0f, 0.5f};
  points.view = {0, 2, 3};
  return points;
}

TEST(OrientedPoints, FileRoundTripKeepsPointsArraysFrameAndTime) {
  TempDir dir;
  const OrientedPoints points = SamplePoints();
  const PolyData data = OrientedPointsToPolyData(points, 12, 0.12);
  EXPECT_TRUE(data.vertices);
  EXPECT_TRUE(data.triangles.empty());
  EXPECT_TRUE(data.lines.empty());
  WritePolyData(dir / "000012.vtp", data);

  const PolyData read = ReadPolyData(dir / "000012.vtp");
  EXPECT_TRUE(read.vertices);  // the file has vertex cells
  const std::vector<std::pair<std::string, double>> fields = {{"frame", 12}, {"time_s", 0.12}};
  EXPECT_EQ(read.field_values, fields);
  const OrientedPoints back = OrientedPointsFromPolyData(read, "000012.vtp");
  ASSERT_EQ(back.size(), 3);
  for (int k = 0; k < 3; ++k) {  // float32 in the file and in memory: exact
    EXPECT_EQ(back.positions[k], points.positions[k]) << k;
    EXPECT_EQ(back.directions[k], points.directions[k]) << k;
    EXPECT_EQ(back.confidence[k], points.confidence[k]) << k;
    EXPECT_EQ(back.view[k], points.view[k]) << k;
  }
}

TEST(OrientedPoints, EmptyCloudRoundTrips) {
  TempDir dir;
  WritePolyData(dir / "empty.vtp", OrientedPointsToPolyData(OrientedPoints{}, 0, 0.0));
  EXPECT_EQ(OrientedPointsFromPolyData(ReadPolyData(dir / "empty.vtp"), "empty.vtp").size(), 0);
}

TEST(OrientedPoints, MissingOrMisshapenArrayIsFormatErrorNamingSource) {
  const PolyData good = OrientedPointsToPolyData(SamplePoints(), 0, 0.0);
  for (const std::string name : {"direction", "confidence", "view"}) {
    PolyData data = good;
    data.point_arrays.erase(data.point_arrays.begin() +
                            (data.FindArray(name) - data.point_arrays.data()));
    EXPECT_EQ(Thrown<FormatError>([&] { OrientedPointsFromPolyData(data, "points/000000.vtp"); }),
              "points/000000.vtp: point array '" + name + "' is missing");
  }
  PolyData data = good;
  data.point_arrays[0] = {"direction", 1, PointArray::Type::kFloat32, {1, 2, 3}};
  EXPECT_EQ(Thrown<FormatError>([&] { OrientedPointsFromPolyData(data, "p.vtp"); }),
            "p.vtp: point array 'direction' has 1 components, expected 3");
  data = good;
  data.point_arrays[2].type = PointArray::Type::kFloat32;
  EXPECT_EQ(Thrown<FormatError>([&] { OrientedPointsFromPolyData(data, "p.vtp"); }),
            "p.vtp: point array 'view' must be int32");
}

}  // namespace
}  // namespace hair4d
