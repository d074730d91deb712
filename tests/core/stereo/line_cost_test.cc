#include "core/stereo/line_cost.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "core/orientation/filter_bank.h"
#include "core/util/error.h"
#include "tests/core/stereo/plane_scene.h"

namespace hair4d {
namespace {

constexpr double kDepth_m = 0.5;

// A few straight strands near the plane z = kDepth_m, slanted in depth, with brightness
// that varies along each strand (so a line-shaped NCC has texture), splatted into the
// camera and blurred to about a pixel's width.
struct StrandScene {
  std::vector<Camera> cameras;
  std::vector<cv::Mat> greys;
  std::vector<OrientationField> fields;
  Eigen::Vector3d point;    // on strand 0, world
  Eigen::Vector3d tangent;  // of strand 0, world
};

struct Strand {
  Eigen::Vector3d start, direction;
  double length_m, phase;
};

cv::Mat RenderStrands(const Camera& camera, const std::vector<Strand>& strands) {
  cv::Mat image(camera.height, camera.width, CV_32F, cv::Scalar(0.1));
  for (const Strand& s : strands) {
    for (double u = 0; u <= s.length_m; u += 0.05e-3) {
      const Eigen::Vector3d x = s.start + u * s.direction;
      const auto q = camera.Project(x);
      if (!q || !camera.InImage(*q, 1.0)) continue;
      const float b = static_cast<float>(
          0.012 * (0.55 + 0.45 * std::sin(900 * u + s.phase) * std::cos(370 * u + 2 * s.phase)));
      const int x0 = static_cast<int>(std::floor(q->x())),
                y0 = static_cast<int>(std::floor(q->y()));
      const float fx = static_cast<float>(q->x() - x0), fy = static_cast<float>(q->y() - y0);
      image.at<float>(y0, x0) += b * (1 - fx) * (1 - fy);
      image.at<float>(y0, x0 + 1) += b * fx * (1 - fy);
      image.at<float>(y0 + 1, x0) += b * (1 - fx) * fy;
      image.at<float>(y0 + 1, x0 + 1) += b * fx * fy;
    }
  }
  cv::GaussianBlur(image, image, cv::Size(0, 0), 0.6);
  cv::min(image, 1.0, image);
  return image;
}

StrandScene MakeScene() {
  StrandScene scene;
  scene.cameras = testing::PlaneRig(160, 120, 240, kDepth_m, 0.15);
  std::vector<Strand> strands;
  cv::RNG rng(7);
  for (int i = 0; i < 6; ++i) {
    const Eigen::Vector3d direction =
        Eigen::Vector3d(1.0, rng.uniform(-0.4, 0.4), rng.uniform(0.3, 0.8)).normalized();
    const Eigen::Vector3d centre(rng.uniform(-0.01, 0.01), -0.03 + 0.012 * i,
                                 kDepth_m + rng.uniform(-0.01, 0.01));
    strands.push_back({centre - 0.06 * direction, direction, 0.12, rng.uniform(0.0, 6.0)});
  }
  scene.point = strands[2].start + 0.06 * strands[2].direction;
  scene.tangent = strands[2].direction;
  FilterBankOptions bank_options;
  const FilterBank bank(bank_options);
  for (const Camera& c : scene.cameras) {
    scene.greys.push_back(RenderStrands(c, strands));
    cv::Mat mask;
    cv::compare(scene.greys.back(), 0.13, mask, cv::CMP_GT);
    cv::dilate(mask, mask, cv::Mat(), cv::Point(-1, -1), 2);
    scene.fields.push_back(
        ComputeOrientationField(scene.greys.back(), mask, bank, OrientationFieldOptions()));
  }
  return scene;
}

TEST(LineCost, LowestAtTheTrueDepthAndDirectionOfAStrand) {
  const StrandScene scene = MakeScene();
  const Camera& ref = scene.cameras[0];
  const LineCost cost(scene.cameras, scene.greys, scene.fields, 0, LineCostOptions());
  const Eigen::Vector2d pixel = *ref.Project(scene.point);
  const double depth = ref.CamFromWorld(scene.point).z();
  const Eigen::Vector3d tangent = ref.R * scene.tangent;
  const LineCostValue truth = cost.Cost(pixel, depth, tangent);
  ASSERT_EQ(truth.views_seen, 3);
  // Other depths on the same ray, 4–20 mm away (0.6–2.9 px in the widest pair).
  for (double dz : {-0.02, -0.01, -0.004, 0.004, 0.01, 0.02}) {
    EXPECT_LT(truth.cost, cost.Cost(pixel, depth + dz, tangent).cost) << "dz " << dz;
  }
  // Other directions through the true point: turned 25° about the ray or about the
  // image-parallel axis across the strand.
  const Eigen::Vector3d ray = ref.CamFromWorld(scene.point).normalized();
  const Eigen::Vector3d across = ray.cross(tangent).normalized();
  for (const Eigen::Vector3d& axis : {ray, across}) {
    for (double angle : {-0.44, 0.44}) {
      const Eigen::Vector3d turned = Eigen::AngleAxisd(angle, axis) * tangent;
      EXPECT_LT(truth.cost, cost.Cost(pixel, depth, turned).cost) << "angle " << angle;
    }
  }
}

TEST(LineCost, TangentOfThePlaneOfTheImageLine) {
  const Camera camera = testing::PlaneRig(160, 120, 240, kDepth_m, 0.15)[1];
  const Eigen::Vector2d pixel(50, 70);
  const double theta = 0.7, depth = 0.48;
  for (double phi : {-1.2, -0.3, 0.0, 0.5, 1.3}) {
    const Eigen::Vector3d t = LineTangentInCam(camera, pixel, theta, depth, phi);
    EXPECT_NEAR(t.norm(), 1.0, 1e-12);
    // The line through the pixel's point along t projects along θ.
    const Eigen::Vector3d x0 = camera.BackProjectCam(pixel, depth);
    const Eigen::Vector2d q = camera.ProjectCam(x0 + 1e-4 * t) - pixel;
    if (std::abs(phi) < 1.2) {
      EXPECT_NEAR(std::abs(q.normalized().dot(Eigen::Vector2d(std::cos(theta), std::sin(theta)))),
                  1.0, 1e-6);
    }
    // φ is the angle between t and the image-parallel direction.
    EXPECT_NEAR(std::asin(std::clamp(t.dot(x0.normalized()), -1.0, 1.0)), phi, 1e-9);
  }
}

TEST(LineCost, ALineNoViewSeesCostsOneWithNoViews) {
  const StrandScene scene = MakeScene();
  const LineCost cost(scene.cameras, scene.greys, scene.fields, 0, LineCostOptions());
  // Behind every source camera: a point 10 m away along a ray at the image corner, with the
  // segment leaving every source image.
  const LineCostValue far = cost.Cost(Eigen::Vector2d(1, 1), 20.0, Eigen::Vector3d(1, 0, 0));
  EXPECT_EQ(far.views_seen, 0);
  EXPECT_EQ(far.cost, 1.0f);
  // A tangent along the reference ray has no image direction.
  const Camera& ref = scene.cameras[0];
  const Eigen::Vector2d pixel(80, 60);
  const Eigen::Vector3d along_ray = ref.BackProjectCam(pixel, 1.0).normalized();
  EXPECT_EQ(cost.Cost(pixel, kDepth_m, along_ray).views_seen, 0);
}

TEST(LineCost, ValidatesOptionsAndInputs) {
  const StrandScene scene = MakeScene();
  LineCostOptions options;
  options.width_samples = 2;
  EXPECT_THROW(LineCost(scene.cameras, scene.greys, scene.fields, 0, options), OptionsError);
  options = LineCostOptions();
  options.source_views = {0};
  EXPECT_THROW(LineCost(scene.cameras, scene.greys, scene.fields, 0, options), MismatchError);
  std::vector<cv::Mat> greys = scene.greys;
  greys.pop_back();
  EXPECT_THROW(LineCost(scene.cameras, greys, scene.fields, 0, LineCostOptions()), MismatchError);
}

}  // namespace
}  // namespace hair4d
