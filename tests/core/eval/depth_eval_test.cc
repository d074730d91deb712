#include "core/eval/depth_eval.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace hair4d {
namespace {

constexpr double kPlaneDepth_m = 0.8;
constexpr double kStrandPitch_m = 0.3e-3;  // horizontal "strands" every 0.3 mm
constexpr double kFocal_px = 2000.0;       // 1 px = 0.4 mm at the plane

// A camera looking down +z at a plane of horizontal strands at z = kPlaneDepth_m.
struct PlaneScene {
  Camera camera = LookAtCamera("cam0", 80, 60, kFocal_px, Eigen::Vector3d::Zero(),
                               Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, -1, 0));
  std::vector<Eigen::Vector3d> points;
  std::vector<std::vector<int>> lines;
  cv::Mat true_depth{60, 80, CV_32F, cv::Scalar(kPlaneDepth_m)};
  cv::Mat true_hair{60, 80, CV_8U, cv::Scalar(255)};

  PlaneScene() {
    const double half_height = 0.5 * kPlaneDepth_m * 60 / kFocal_px + 0.002;
    const double half_width = 0.5 * kPlaneDepth_m * 80 / kFocal_px + 0.002;
    for (double y = -half_height; y <= half_height; y += kStrandPitch_m) {
      lines.push_back({static_cast<int>(points.size()), static_cast<int>(points.size()) + 1});
      points.emplace_back(-half_width, y, kPlaneDepth_m);
      points.emplace_back(half_width, y, kPlaneDepth_m);
    }
  }
  StrandDistance Index() const { return StrandDistance(points, lines, kStrandSpacing_m); }
};

TEST(ScoreDepthMap, TrueDepthScoresNearZeroAndComplete) {
  const PlaneScene scene;
  const DepthScores s = ScoreDepthMap(scene.camera, scene.true_depth, scene.true_depth,
                                      scene.true_hair, scene.Index());
  EXPECT_EQ(s.valid_pixels, 80 * 60);
  EXPECT_LT(s.accuracy_median_mm, 0.2);
  EXPECT_LT(s.accuracy_p90_mm, 0.2);
  EXPECT_DOUBLE_EQ(s.accuracy_within_2mm, 1.0);
  EXPECT_DOUBLE_EQ(s.completeness_2mm, 1.0);
  EXPECT_NEAR(s.depth_error_median_mm, 0.0, 1e-6);
}

TEST(ScoreDepthMap, OffsetDepthIsInaccurateAndIncompleteAt2mm) {
  const PlaneScene scene;
  const cv::Mat offset = scene.true_depth + 5e-3;
  const DepthScores s =
      ScoreDepthMap(scene.camera, offset, scene.true_depth, scene.true_hair, scene.Index());
  EXPECT_NEAR(s.accuracy_median_mm, 5.0, 0.1);
  EXPECT_DOUBLE_EQ(s.accuracy_within_2mm, 0.0);
  EXPECT_DOUBLE_EQ(s.completeness_2mm, 0.0);
  EXPECT_NEAR(s.depth_error_median_mm, 5.0, 1e-3);
}

TEST(ScoreDepthMap, HalfEmptyMapIsHalfComplete) {
  const PlaneScene scene;
  cv::Mat half = scene.true_depth.clone();
  half(cv::Rect(0, 0, 40, 60)).setTo(std::numeric_limits<float>::quiet_NaN());
  const DepthScores s =
      ScoreDepthMap(scene.camera, half, scene.true_depth, scene.true_hair, scene.Index());
  EXPECT_EQ(s.valid_pixels, 40 * 60);
  // One pixel spans 0.4 mm, so the 5 columns of the empty half next to the cut
  // lie within 2 mm of the reconstructed half.
  EXPECT_NEAR(s.completeness_2mm, 45.0 / 80.0, 0.01);
}

TEST(ScoreDepthMap, EmptyMapScoresZeroCompleteness) {
  const PlaneScene scene;
  const cv::Mat empty(60, 80, CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  const DepthScores s =
      ScoreDepthMap(scene.camera, empty, scene.true_depth, scene.true_hair, scene.Index());
  EXPECT_EQ(s.valid_pixels, 0);
  EXPECT_TRUE(std::isnan(s.accuracy_median_mm));
  EXPECT_DOUBLE_EQ(s.completeness_5mm, 0.0);
}

TEST(MedianSmoothedTruth, RemovesIsolatedOutliersAndKeepsBackgroundInvalid) {
  cv::Mat depth(20, 20, CV_32F, cv::Scalar(1.0));
  cv::Mat hair(20, 20, CV_8U, cv::Scalar(255));
  depth.at<float>(10, 10) = 1.5f;
  hair.at<uchar>(0, 0) = 0;
  const cv::Mat smoothed = MedianSmoothedTruth(depth, hair, 5);
  EXPECT_FLOAT_EQ(smoothed.at<float>(10, 10), 1.0f);
  EXPECT_TRUE(std::isnan(smoothed.at<float>(0, 0)));
}

TEST(ScoreOrientation, ErrorIsTheAngleBetweenLinesInDegrees) {
  constexpr double kTrueAngle_rad = 0.3;
  constexpr double kOffset_deg = 10.0;
  const cv::Mat hair(10, 10, CV_8U, cv::Scalar(255));
  const cv::Mat true_re(10, 10, CV_32F, cv::Scalar(std::cos(2 * kTrueAngle_rad)));
  const cv::Mat true_im(10, 10, CV_32F, cv::Scalar(std::sin(2 * kTrueAngle_rad)));
  const double est = kTrueAngle_rad + kOffset_deg * M_PI / 180.0;
  const cv::Mat re(10, 10, CV_32F, cv::Scalar(0.5 * std::cos(2 * est)));
  const cv::Mat im(10, 10, CV_32F, cv::Scalar(0.5 * std::sin(2 * est)));
  const cv::Mat conf(10, 10, CV_32F, cv::Scalar(0.5));
  const OrientationScores s = ScoreOrientation(re, im, conf, true_re, true_im, hair);
  EXPECT_EQ(s.pixels, 100);
  EXPECT_NEAR(s.median_error_deg, kOffset_deg, 1e-3);
  // An orientation is a line: theta and theta + 180° are the same.
  const OrientationScores same = ScoreOrientation(true_re, true_im, conf, true_re, true_im, hair);
  EXPECT_NEAR(same.median_error_deg, 0.0, 1e-6);
}

TEST(BoxSmoothedTrueOrientation, AveragesOverHairAndMeasuresAgreement) {
  // Left of column 10 the strands run along x (doubled angle 0: re 1), right of it
  // along y (doubled angle π: re −1). Row 0 is not hair and holds a third orientation
  // that must not leak into the average.
  const int width = 20, height = 10;
  cv::Mat hair(height, width, CV_8U, cv::Scalar(255));
  hair.row(0).setTo(0);
  cv::Mat re(height, width, CV_32F, cv::Scalar(1.0f)), im(height, width, CV_32F, cv::Scalar(0.0f));
  re(cv::Rect(10, 0, 10, height)).setTo(-1.0f);
  re.row(0).setTo(0.0f);
  im.row(0).setTo(1.0f);
  const SmoothedOrientation s = BoxSmoothedTrueOrientation(re, im, hair, 5);
  // Far from the boundary, next to the non-hair row: the true field, fully coherent.
  EXPECT_NEAR(s.re.at<float>(1, 3), 1.0f, 1e-6);
  EXPECT_NEAR(s.im.at<float>(1, 3), 0.0f, 1e-6);
  EXPECT_NEAR(s.coherence.at<float>(1, 3), 1.0f, 1e-6);
  // Column 9: its 5-wide window holds 3 columns of one orientation and 2 of the other.
  EXPECT_NEAR(s.re.at<float>(5, 9), 0.2f, 1e-6);
  EXPECT_NEAR(s.coherence.at<float>(5, 9), 0.2f, 1e-6);
  EXPECT_NEAR(s.re.at<float>(5, 10), -0.2f, 1e-6);
  // Not hair: zero.
  EXPECT_EQ(s.re.at<float>(0, 3), 0.0f);
  EXPECT_EQ(s.coherence.at<float>(0, 3), 0.0f);
  // Scored as an estimate, the average is exact away from the boundary.
  const OrientationScores scores = ScoreOrientation(s.re, s.im, s.coherence, re, im, hair);
  EXPECT_EQ(scores.pixels, width * (height - 1));
  EXPECT_NEAR(scores.median_error_deg, 0.0, 1e-4);
}

}  // namespace
}  // namespace hair4d
