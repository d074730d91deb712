#include "core/stereo/strand_direction.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/util/error.h"
#include "tests/core/stereo/plane_scene.h"

namespace hair4d {
namespace {

constexpr double kDepth_m = 0.5;

// The field every camera sees of strands with world tangent `tangent` on the plane
// z = kDepth_m: at each pixel, the image direction of the tangent at the plane's point,
// confidence 1, full mask. `turn_rad` turns the field (a view that sees other strands).
OrientationField ParallelStrandField(const Camera& camera, const Eigen::Vector3d& tangent,
                                     double turn_rad = 0.0) {
  OrientationField field;
  field.re.create(camera.height, camera.width, CV_32F);
  field.im.create(camera.height, camera.width, CV_32F);
  field.confidence = cv::Mat::ones(camera.height, camera.width, CV_32F);
  field.theta.create(camera.height, camera.width, CV_32F);
  field.mask = cv::Mat(camera.height, camera.width, CV_8U, cv::Scalar(255));
  const Eigen::Vector3d centre = camera.Center();
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      const Eigen::Vector3d ray = camera.BackProject(Eigen::Vector2d(x, y), 1.0) - centre;
      const Eigen::Vector3d point = centre + ray * ((kDepth_m - centre.z()) / ray.z());
      const Eigen::Vector2d a = *camera.Project(point), b = *camera.Project(point + 1e-4 * tangent);
      const double theta = std::atan2(b.y() - a.y(), b.x() - a.x()) + turn_rad;
      field.re.at<float>(y, x) = static_cast<float>(std::cos(2 * theta));
      field.im.at<float>(y, x) = static_cast<float>(std::sin(2 * theta));
      field.theta.at<float>(y, x) = static_cast<float>(std::fmod(theta + 2 * M_PI, M_PI));
    }
  }
  return field;
}

double MedianAngleDeg(const StrandDirectionMap& map, const Eigen::Vector3d& tangent, int* count) {
  std::vector<double> angles;
  for (int y = 0; y < map.direction.rows; ++y) {
    for (int x = 0; x < map.direction.cols; ++x) {
      const cv::Vec3f d = map.direction.at<cv::Vec3f>(y, x);
      if (!std::isfinite(d[0])) continue;
      const double c = std::abs(Eigen::Vector3d(d[0], d[1], d[2]).dot(tangent));
      angles.push_back(std::acos(std::min(1.0, c)) * 180 / M_PI);
    }
  }
  *count = static_cast<int>(angles.size());
  if (angles.empty()) return 180;
  std::nth_element(angles.begin(), angles.begin() + angles.size() / 2, angles.end());
  return angles[angles.size() / 2];
}

struct Scene {
  std::vector<Camera> cameras = testing::PlaneRig(80, 60, 120, kDepth_m, 0.15);
  Eigen::Vector3d tangent = Eigen::Vector3d(0.3, 1.0, 0.6).normalized();  // slanted in depth
  cv::Mat depth = cv::Mat(60, 80, CV_32F, cv::Scalar(kDepth_m));
};

TEST(StrandDirection, RecoversTheTangentOfAPlaneOfParallelStrands) {
  const Scene s;
  std::vector<OrientationField> fields;
  for (const Camera& c : s.cameras) fields.push_back(ParallelStrandField(c, s.tangent));
  StrandDirectionSummary summary;
  const StrandDirectionMap map =
      EstimateStrandDirections(s.cameras, fields, 0, s.depth, StrandDirectionOptions(), &summary);
  int count = 0;
  EXPECT_LT(MedianAngleDeg(map, s.tangent, &count), 0.5);
  EXPECT_GT(count, 0.9 * 80 * 60);
  EXPECT_EQ(summary.depth_pixels, 80 * 60);
  EXPECT_EQ(summary.direction_pixels, count);
}

TEST(StrandDirection, DropsAViewThatSeesOtherStrands) {
  const Scene s;
  std::vector<OrientationField> fields;
  for (const Camera& c : s.cameras) fields.push_back(ParallelStrandField(c, s.tangent));
  fields[2] = ParallelStrandField(s.cameras[2], s.tangent, 0.7);  // 40° off
  StrandDirectionOptions options;
  int count = 0;
  const StrandDirectionMap robust =
      EstimateStrandDirections(s.cameras, fields, 0, s.depth, options);
  EXPECT_LT(MedianAngleDeg(robust, s.tangent, &count), 1.0);
  options.max_residual_deg = 90;  // never drop a view
  const StrandDirectionMap plain = EstimateStrandDirections(s.cameras, fields, 0, s.depth, options);
  EXPECT_GT(MedianAngleDeg(plain, s.tangent, &count), 3.0);
}

TEST(StrandDirection, NeedsTwoViewsAtThePoint) {
  const Scene s;
  std::vector<OrientationField> fields;
  for (const Camera& c : s.cameras) {
    OrientationField f = ParallelStrandField(c, s.tangent);
    if (&c != &s.cameras[0]) f.mask.setTo(0);  // no other view has hair there
    fields.push_back(f);
  }
  StrandDirectionSummary summary;
  const StrandDirectionMap map =
      EstimateStrandDirections(s.cameras, fields, 0, s.depth, StrandDirectionOptions(), &summary);
  EXPECT_EQ(summary.direction_pixels, 0);
  EXPECT_EQ(summary.too_few_views, 80 * 60);
  EXPECT_EQ(cv::countNonZero(map.confidence), 0);
}

TEST(StrandDirection, SameResultWithOneOrTwoThreads) {
  const Scene s;
  std::vector<OrientationField> fields;
  for (const Camera& c : s.cameras) fields.push_back(ParallelStrandField(c, s.tangent, 0.01));
  StrandDirectionOptions one, two;
  one.num_threads = 1;
  two.num_threads = 2;
  const StrandDirectionMap a = EstimateStrandDirections(s.cameras, fields, 0, s.depth, one);
  const StrandDirectionMap b = EstimateStrandDirections(s.cameras, fields, 0, s.depth, two);
  EXPECT_EQ(cv::norm(a.confidence, b.confidence, cv::NORM_INF), 0.0);
  cv::Mat diff;
  cv::absdiff(a.direction, b.direction, diff);
  cv::patchNaNs(diff, 0);
  EXPECT_EQ(cv::norm(diff, cv::NORM_INF), 0.0);
}

TEST(StrandDirection, RejectsMismatchedInputsAndOptions) {
  const Scene s;
  std::vector<OrientationField> fields;
  for (const Camera& c : s.cameras) fields.push_back(ParallelStrandField(c, s.tangent));
  EXPECT_THROW(EstimateStrandDirections(s.cameras, fields, 0, cv::Mat(10, 10, CV_32F),
                                        StrandDirectionOptions()),
               MismatchError);
  EXPECT_THROW(EstimateStrandDirections(s.cameras, fields, 7, s.depth, StrandDirectionOptions()),
               MismatchError);
  StrandDirectionOptions bad;
  bad.max_residual_deg = 0;
  EXPECT_THROW(EstimateStrandDirections(s.cameras, fields, 0, s.depth, bad), OptionsError);
}

}  // namespace
}  // namespace hair4d
