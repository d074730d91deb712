#include "core/mesh/depth_mesh.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>

#include "core/geometry/camera.h"
#include "core/util/error.h"

namespace hair4d {
namespace {

constexpr double kMaxPositionError_m = 1e-6;
constexpr double kMaxProjectionError_px = 1e-4;
constexpr double kMinNormalAlignment = 1.0 - 1e-6;  // cosine to the expected normal
constexpr int kWidth = 20;
constexpr int kHeight = 15;
constexpr int kFullGridTriangles = 2 * (kWidth - 1) * (kHeight - 1);

Camera TestCamera() {
  return LookAtCamera("ref", kWidth, kHeight, 25.0, Eigen::Vector3d(0.1, -0.2, 0.0),
                      Eigen::Vector3d(0.1, -0.2, 1.0), Eigen::Vector3d(0, -1, 0));
}

DepthMap ConstantDepth(float z) {
  DepthMap d;
  d.camera = TestCamera();
  d.depth_m = cv::Mat(kHeight, kWidth, CV_32F, cv::Scalar(z));
  d.confidence = cv::Mat(kHeight, kWidth, CV_32F, cv::Scalar(0.75f));
  return d;
}

std::string Message(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(DepthMesh, PlaneGivesFlatMeshFacingCamera) {
  // A tilted plane: on a plane 1/z is affine in the pixel coordinates.
  DepthMap d = ConstantDepth(1.0f);
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      d.depth_m.at<float>(y, x) = 1.0f / (1.0f - 0.01f * x + 0.004f * y);
    }
  }
  DepthMeshSummary summary;
  const PolyData mesh = DepthMapToMesh(DepthMeshOptions(), d, &summary);
  ASSERT_EQ(static_cast<int>(mesh.triangles.size()), kFullGridTriangles);
  ASSERT_EQ(static_cast<int>(mesh.points.size()), kWidth * kHeight);
  EXPECT_EQ(summary.cut_edges, 0);

  // Plane through three of the vertices; every vertex must lie on it.
  const Eigen::Vector3d p0 = d.camera.BackProject({0, 0}, d.depth_m.at<float>(0, 0));
  const Eigen::Vector3d p1 =
      d.camera.BackProject({kWidth - 1, 0}, d.depth_m.at<float>(0, kWidth - 1));
  const Eigen::Vector3d p2 =
      d.camera.BackProject({0, kHeight - 1}, d.depth_m.at<float>(kHeight - 1, 0));
  Eigen::Vector3d plane_normal = (p1 - p0).cross(p2 - p0).normalized();
  if (plane_normal.dot(d.camera.Center() - p0) < 0) plane_normal = -plane_normal;
  const PointArray* normals = mesh.FindArray("normal");
  ASSERT_NE(normals, nullptr);
  ASSERT_EQ(normals->components, 3);
  for (size_t v = 0; v < mesh.points.size(); ++v) {
    EXPECT_NEAR((mesh.points[v] - p0).dot(plane_normal), 0.0, kMaxPositionError_m);
    const Eigen::Vector3d n(normals->values[3 * v], normals->values[3 * v + 1],
                            normals->values[3 * v + 2]);
    EXPECT_GT(n.dot(plane_normal), kMinNormalAlignment);
  }
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d n =
        (mesh.points[t[1]] - mesh.points[t[0]]).cross(mesh.points[t[2]] - mesh.points[t[0]]);
    EXPECT_GT(n.dot(d.camera.Center() - mesh.points[t[0]]), 0.0);
  }
  const PointArray* confidence = mesh.FindArray("confidence");
  ASSERT_NE(confidence, nullptr);
  EXPECT_DOUBLE_EQ(confidence->values[0], 0.75);
}

TEST(DepthMesh, VerticesBackProjectToTheirDepth) {
  DepthMap d = ConstantDepth(1.0f);
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) d.depth_m.at<float>(y, x) = 0.9f + 0.002f * (x + y);
  }
  const PolyData mesh = DepthMapToMesh(DepthMeshOptions(), d);
  const PointArray* ids = mesh.FindArray("vertex_id");
  ASSERT_NE(ids, nullptr);
  ASSERT_EQ(ids->type, PointArray::Type::kInt32);
  ASSERT_EQ(ids->values.size(), mesh.points.size());
  for (size_t v = 0; v < mesh.points.size(); ++v) {
    const int p = static_cast<int>(ids->values[v]);
    const int x = p % kWidth;
    const int y = p / kWidth;
    const Eigen::Vector3d in_cam = d.camera.CamFromWorld(mesh.points[v]);
    EXPECT_NEAR(in_cam.z(), d.depth_m.at<float>(y, x), kMaxPositionError_m);
    const Eigen::Vector2d pixel = d.camera.ProjectCam(in_cam);
    EXPECT_NEAR(pixel.x(), x, kMaxProjectionError_px);
    EXPECT_NEAR(pixel.y(), y, kMaxProjectionError_px);
  }
}

TEST(DepthMesh, StepIsCut) {
  DepthMap d = ConstantDepth(1.0f);
  d.depth_m.colRange(kWidth / 2, kWidth).setTo(1.2f);
  DepthMeshSummary summary;
  const PolyData mesh = DepthMapToMesh(DepthMeshOptions(), d, &summary);
  EXPECT_EQ(summary.cut_edges, kHeight);
  EXPECT_EQ(static_cast<int>(mesh.triangles.size()), kFullGridTriangles - 2 * (kHeight - 1));
  for (const auto& t : mesh.triangles) {
    const double z0 = d.camera.CamFromWorld(mesh.points[t[0]]).z();
    for (int j = 1; j < 3; ++j) {
      EXPECT_NEAR(d.camera.CamFromWorld(mesh.points[t[j]]).z(), z0, kMaxPositionError_m);
    }
  }
  // A 25% jump passes a 50% threshold.
  DepthMeshOptions loose;
  loose.max_relative_jump = 0.5;
  EXPECT_EQ(static_cast<int>(DepthMapToMesh(loose, d).triangles.size()), kFullGridTriangles);
  // So does any jump below the absolute threshold.
  DepthMeshOptions absolute;
  absolute.max_absolute_jump_m = 0.25;
  EXPECT_EQ(static_cast<int>(DepthMapToMesh(absolute, d).triangles.size()), kFullGridTriangles);
}

TEST(DepthMesh, InvalidPixelLeavesOneTrianglePerTouchingQuad) {
  DepthMap d = ConstantDepth(1.0f);
  d.depth_m.at<float>(7, 9) = std::numeric_limits<float>::quiet_NaN();
  DepthMeshSummary summary;
  const PolyData mesh = DepthMapToMesh(DepthMeshOptions(), d, &summary);
  EXPECT_EQ(summary.valid_pixels, kWidth * kHeight - 1);
  EXPECT_EQ(static_cast<int>(mesh.triangles.size()), kFullGridTriangles - 4);
  EXPECT_EQ(static_cast<int>(mesh.points.size()), kWidth * kHeight - 1);
}

TEST(DepthMesh, TinyComponentsDropped) {
  DepthMap d = ConstantDepth(1.0f);
  // Cut a 3×3 island off by an invalid ring: 8 triangles.
  d.depth_m(cv::Rect(12, 2, 5, 5)).setTo(std::numeric_limits<float>::quiet_NaN());
  d.depth_m(cv::Rect(13, 3, 3, 3)).setTo(1.0f);
  DepthMeshSummary summary;
  DepthMeshOptions options;
  options.min_component_triangles = 10;
  const PolyData mesh = DepthMapToMesh(options, d, &summary);
  EXPECT_EQ(summary.dropped_triangles, 8);
  options.min_component_triangles = 1;
  DepthMeshSummary all;
  DepthMapToMesh(options, d, &all);
  EXPECT_EQ(all.triangles, summary.triangles + 8);
  EXPECT_EQ(all.vertices, summary.vertices + 9);
}

TEST(DepthMesh, OptionsValidationNamesFieldValueAndRule) {
  DepthMeshOptions o;
  o.max_relative_jump = 0.0;
  EXPECT_NE(Message([&] { o.Validate(); }).find("DepthMeshOptions.max_relative_jump: 0"),
            std::string::npos);
  o = DepthMeshOptions();
  o.max_absolute_jump_m = -1.0;
  EXPECT_NE(Message([&] { o.Validate(); }).find("DepthMeshOptions.max_absolute_jump_m: -1"),
            std::string::npos);
  o = DepthMeshOptions();
  o.min_component_triangles = 0;
  EXPECT_NE(Message([&] {
              o.Validate();
            }).find("DepthMeshOptions.min_component_triangles: 0 must be >= 1"),
            std::string::npos);
  DepthMap d = ConstantDepth(1.0f);
  d.camera.width = 21;
  EXPECT_NE(Message([&] { DepthMapToMesh(DepthMeshOptions(), d); }).find("camera ref: size 21x15"),
            std::string::npos);
}

}  // namespace
}  // namespace hair4d
