#include "core/geometry/camera.h"

#include <gtest/gtest.h>

#include <random>

#include "core/geometry/rig.h"

namespace hair4d {
namespace {

constexpr double kMaxRoundTripError_px = 1e-6;
constexpr double kMaxRoundTripError_m = 1e-9;
constexpr double kRotationTolerance = 1e-12;

Camera TestCamera(bool distorted) {
  Camera cam = LookAtCamera("cam0", 640, 480, 600.0, Eigen::Vector3d(0.3, -0.2, -1.5),
                            Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, -1, 0));
  cam.fy = 605.0;
  cam.cx = 321.7;
  cam.cy = 238.2;
  if (distorted) cam.distortion = {-0.21, 0.05, 1e-3, -5e-4, 0.01};
  return cam;
}

class CameraRoundTrip : public ::testing::TestWithParam<bool> {};

TEST_P(CameraRoundTrip, BackProjectThenProjectReturnsPixelAndDepth) {
  const Camera cam = TestCamera(GetParam());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.5, cam.width - 0.5);
  std::uniform_real_distribution<double> v(-0.5, cam.height - 0.5);
  std::uniform_real_distribution<double> depth(0.3, 4.0);
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector2d pixel(u(rng), v(rng));
    const double depth_m = depth(rng);
    const Eigen::Vector3d point_in_world = cam.BackProject(pixel, depth_m);
    EXPECT_NEAR(cam.CamFromWorld(point_in_world).z(), depth_m, kMaxRoundTripError_m);
    const std::optional<Eigen::Vector2d> back = cam.Project(point_in_world);
    ASSERT_TRUE(back.has_value());
    EXPECT_LT((*back - pixel).norm(), kMaxRoundTripError_px) << pixel.transpose();
  }
}

TEST_P(CameraRoundTrip, ProjectThenBackProjectReturnsPoint) {
  const Camera cam = TestCamera(GetParam());
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> xy(-0.4, 0.4);
  std::uniform_real_distribution<double> z(0.5, 3.0);
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3d point_in_cam(xy(rng) * 0.8, xy(rng) * 0.6, z(rng));
    const Eigen::Vector3d point_in_world = cam.WorldFromCam(point_in_cam);
    const Eigen::Vector2d pixel = *cam.Project(point_in_world);
    EXPECT_LT((cam.BackProject(pixel, point_in_cam.z()) - point_in_world).norm(), 1e-8);
  }
}

INSTANTIATE_TEST_SUITE_P(WithAndWithoutDistortion, CameraRoundTrip, ::testing::Bool(),
                         [](const ::testing::TestParamInfo<bool>& info) {
                           return info.param ? "Distorted" : "Pinhole";
                         });

TEST(Camera, DistortionMovesPixelsAwayFromPinholeProjection) {
  const Camera pinhole = TestCamera(false);
  const Camera distorted = TestCamera(true);
  const Eigen::Vector3d point_in_cam(0.3, 0.2, 1.0);
  EXPECT_GT((pinhole.ProjectCam(point_in_cam) - distorted.ProjectCam(point_in_cam)).norm(), 5.0);
  EXPECT_TRUE(distorted.HasDistortion());
  EXPECT_FALSE(pinhole.HasDistortion());
}

TEST(Camera, PinholeConventions) {
  Camera cam;
  cam.width = 640;
  cam.height = 480;
  cam.fx = 500;
  cam.fy = 400;
  cam.cx = 319.5;
  cam.cy = 239.5;
  EXPECT_EQ(cam.ProjectCam(Eigen::Vector3d(0, 0, 2)), Eigen::Vector2d(319.5, 239.5));
  // x right, y down.
  EXPECT_EQ(cam.ProjectCam(Eigen::Vector3d(1, 0.5, 2)), Eigen::Vector2d(569.5, 339.5));
  EXPECT_EQ(cam.Normalize(Eigen::Vector2d(569.5, 339.5)), Eigen::Vector2d(0.5, 0.25));
  Eigen::Matrix3d k;
  k << 500, 0, 319.5, 0, 400, 239.5, 0, 0, 1;
  EXPECT_EQ(cam.K(), k);
  // Behind or on the camera plane there is no projection.
  EXPECT_FALSE(cam.Project(Eigen::Vector3d(0, 0, -1)).has_value());
  EXPECT_FALSE(cam.Project(Eigen::Vector3d(1, 1, 0)).has_value());
  // Pixel (0,0) is the centre of the top-left pixel: image spans [-0.5, w-0.5).
  EXPECT_TRUE(cam.InImage(Eigen::Vector2d(-0.5, -0.5)));
  EXPECT_FALSE(cam.InImage(Eigen::Vector2d(639.5, 0)));
  EXPECT_FALSE(cam.InImage(Eigen::Vector2d(10, 10), 11.0));
}

TEST(Camera, CenterAndOpticalAxis) {
  const Camera cam = TestCamera(false);
  EXPECT_LT(cam.CamFromWorld(cam.Center()).norm(), 1e-12);
  const Eigen::Vector3d ahead = cam.Center() + 2.0 * cam.OpticalAxis();
  EXPECT_LT((cam.CamFromWorld(ahead) - Eigen::Vector3d(0, 0, 2)).norm(), 1e-12);
}

TEST(LookAtCamera, TargetProjectsToPrincipalPointAndEyeIsCenter) {
  const Eigen::Vector3d eye(0.4, -0.3, 1.2), target(0.05, 0.1, -0.02);
  const Camera cam = LookAtCamera("c", 640, 480, 700.0, eye, target, Eigen::Vector3d(0, 0, 1));
  EXPECT_EQ(cam.cx, 319.5);
  EXPECT_EQ(cam.cy, 239.5);
  EXPECT_EQ(cam.fx, 700.0);
  EXPECT_EQ(cam.fy, 700.0);
  EXPECT_LT((*cam.Project(target) - Eigen::Vector2d(319.5, 239.5)).norm(), 1e-9);
  EXPECT_LT((cam.Center() - eye).norm(), 1e-12);
  EXPECT_LT((cam.OpticalAxis() - (target - eye).normalized()).norm(), 1e-12);
  EXPECT_LT((cam.R * cam.R.transpose() - Eigen::Matrix3d::Identity()).norm(), kRotationTolerance);
  EXPECT_NEAR(cam.R.determinant(), 1.0, kRotationTolerance);
}

TEST(LookAtCamera, WorldUpAppearsUpInImage) {
  for (const Eigen::Vector3d& up : {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, -1, 0),
                                    Eigen::Vector3d(1, 1, 0).normalized()}) {
    const Eigen::Vector3d target(0, 0, 0);
    // An eye off the up axis, 1.5 m away.
    const Eigen::Vector3d side = up.unitOrthogonal();
    const Eigen::Vector3d eye = target + 1.5 * side + 0.3 * up;
    const Camera cam = LookAtCamera("c", 640, 480, 600.0, eye, target, up);
    const Eigen::Vector2d centre = *cam.Project(target);
    const Eigen::Vector2d above = *cam.Project(target + 0.1 * up);
    // Image y grows downward: "above" has a smaller row, same column.
    EXPECT_LT(above.y(), centre.y() - 10.0) << up.transpose();
    EXPECT_NEAR(above.x(), centre.x(), 1e-9) << up.transpose();
    // Image x (right) is perpendicular to up and to the viewing direction.
    EXPECT_NEAR(cam.R.row(0).dot(up), 0.0, 1e-12);
  }
}

TEST(Rig, FindCameraAndFrameTime) {
  Rig rig;
  rig.frame_rate_hz = 50.0;
  rig.cameras.push_back(TestCamera(false));
  rig.cameras.push_back(TestCamera(false));
  rig.cameras[1].name = "cam1";
  rig.cameras[1].time_offset_s = 0.002;
  EXPECT_EQ(rig.FindCamera("cam1"), std::optional<int>(1));
  EXPECT_EQ(rig.FindCamera("cam0"), std::optional<int>(0));
  EXPECT_FALSE(rig.FindCamera("cam7").has_value());
  EXPECT_DOUBLE_EQ(rig.FrameTime(0, 10), 0.2);
  EXPECT_DOUBLE_EQ(rig.FrameTime(1, 10), 0.202);
}

}  // namespace
}  // namespace hair4d
