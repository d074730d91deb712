#include "pipeline/output_folder.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "core/io/exr_map.h"
#include "core/io/vtk_polydata.h"
#include "core/util/error.h"
#include "tests/support/temp_dir.h"
#include "tests/support/thrown.h"

namespace hair4d {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;
using testing::Thrown;

constexpr int kWidth = 12;
constexpr int kHeight = 8;

Rig TwoCameraRig() {
  Rig rig;
  rig.frame_rate_hz = 50;
  const Eigen::Vector3d target(0, 0, 0.6), up(0, -1, 0);
  rig.cameras = {LookAtCamera("cam0", kWidth, kHeight, 20, {-0.1, 0, 0}, target, up),
                 LookAtCamera("cam1", kWidth, kHeight, 20, {0.1, 0, 0}, target, up)};
  return rig;
}

TEST(OutputFolder, StrandStereoPaths) {
  const OutputFolder out("/out", TwoCameraRig());
  EXPECT_EQ(out.DirectionPath(1, 7), fs::path("/out/direction/cam1/000007.exr"));
  EXPECT_EQ(out.PointsPath(7), fs::path("/out/points/000007.vtp"));
  EXPECT_EQ(out.PointsPvdPath(), fs::path("/out/points/points.pvd"));
}

TEST(OutputFolder, DirectionRoundTripWithCameraHeader) {
  TempDir dir;
  const Rig rig = TwoCameraRig();
  const OutputFolder out(dir.path(), rig);
  cv::Mat direction(kHeight, kWidth, CV_32FC3, cv::Scalar(0, 0.6, 0.8));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  direction.at<cv::Vec3f>(2, 3) = cv::Vec3f(nan, nan, nan);
  out.WriteDirection(1, 4, direction);

  cv::Mat back = out.ReadDirection(1, 4);
  ASSERT_EQ(back.type(), CV_32FC3);
  EXPECT_TRUE(std::isnan(back.at<cv::Vec3f>(2, 3)[0]));
  back.at<cv::Vec3f>(2, 3) = direction.at<cv::Vec3f>(2, 3) = cv::Vec3f(0, 0, 0);
  EXPECT_EQ(cv::norm(back, direction, cv::NORM_INF), 0.0);

  const DirectionMapFile file = ReadDirectionMap(out.DirectionPath(1, 4));
  EXPECT_EQ(file.header.kind, "direction");
  EXPECT_EQ(file.header.camera, "cam1");
  EXPECT_EQ(file.header.frame, 4);
  EXPECT_TRUE(file.header.K.isApprox(rig.cameras[1].K(), 1e-6));
  const Eigen::Matrix3d rotation = file.header.cam_from_world.topLeftCorner<3, 3>();
  EXPECT_TRUE(rotation.isApprox(rig.cameras[1].R, 1e-6));
  EXPECT_EQ(file.header.source_views, (std::vector<std::string>{"cam0", "cam1"}));
}

TEST(OutputFolder, DirectionOfAnotherSizeIsMismatchErrorNamingFile) {
  TempDir dir;
  const OutputFolder out(dir.path(), TwoCameraRig());
  out.WriteDirection(0, 0, cv::Mat(kHeight / 2, kWidth, CV_32FC3, cv::Scalar(1, 0, 0)));
  EXPECT_EQ(Thrown<MismatchError>([&] { out.ReadDirection(0, 0); }),
            out.DirectionPath(0, 0).string() + ": direction map is 12x4, camera 'cam0' is 12x8");
}

TEST(OutputFolder, PointsRoundTripAndPvd) {
  TempDir dir;
  const OutputFolder out(dir.path(), TwoCameraRig());
  OrientedPoints points;
  points.positions = {{0.01f, 0.02f, 0.6f}, {-0.03f, 0.0f, 0.62f}};
  points.directions = {{1, 0, 0}, {0, 0.6f, 0.8f}};
  points.confidence = {0.5f, 0.75f};
  points.view = {0, 1};
  out.WritePoints(5, points);
  out.WritePoints(6, OrientedPoints{});
  out.WritePointsPvd({5, 6});

  const OrientedPoints back = out.ReadPoints(5);
  ASSERT_EQ(back.size(), 2);
  EXPECT_EQ(back.positions[1], points.positions[1]);
  EXPECT_EQ(back.directions[1], points.directions[1]);
  EXPECT_EQ(back.confidence[0], 0.5f);
  EXPECT_EQ(back.view[1], 1);
  EXPECT_EQ(out.ReadPoints(6).size(), 0);

  const PolyData data = ReadPolyData(out.PointsPath(5));
  EXPECT_TRUE(data.vertices);
  const std::vector<std::pair<std::string, double>> fields = {{"frame", 5}, {"time_s", 0.1}};
  EXPECT_EQ(data.field_values, fields);

  const std::vector<PvdEntry> entries = ReadPvd(out.PointsPvdPath());
  ASSERT_EQ(entries.size(), 2u);
  EXPECT_EQ(entries[0].file, "000005.vtp");
  EXPECT_EQ(entries[0].time_s, 0.1);
  EXPECT_EQ(entries[1].file, "000006.vtp");
  EXPECT_EQ(entries[1].time_s, 0.12);
}

TEST(OutputFolder, PointsFileWithoutArraysIsFormatErrorNamingFile) {
  TempDir dir;
  const OutputFolder out(dir.path(), TwoCameraRig());
  PolyData mesh;
  mesh.points = {{0, 0, 1}};
  WritePolyData(out.PointsPath(0), mesh);
  EXPECT_EQ(Thrown<FormatError>([&] { out.ReadPoints(0); }),
            out.PointsPath(0).string() + ": point array 'direction' is missing");
}

}  // namespace
}  // namespace hair4d
