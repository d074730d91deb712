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

TEST(ScoreDepthMap, PrecisionIsTheShareWithin2mmAndTheFScoreCombinesItWithCompleteness) {
  const PlaneScene scene;
  const DepthScores exact = ScoreDepthMap(scene.camera, scene.true_depth, scene.true_depth,
                                          scene.true_hair, scene.Index());
  EXPECT_DOUBLE_EQ(exact.precision_2mm, 1.0);
  EXPECT_DOUBLE_EQ(exact.f_score_2mm, 1.0);
  // The left half 5 mm off: precision 1/2; completeness 1/2 plus the 5 columns of the
  // offset half within 2 mm of the right half's edge (as in HalfEmptyMapIsHalfComplete).
  cv::Mat half = scene.true_depth.clone();
  half(cv::Rect(0, 0, 40, 60)) += 5e-3;
  const DepthScores s =
      ScoreDepthMap(scene.camera, half, scene.true_depth, scene.true_hair, scene.Index());
  EXPECT_DOUBLE_EQ(s.precision_2mm, 0.5);
  EXPECT_DOUBLE_EQ(s.precision_2mm, s.accuracy_within_2mm);
  EXPECT_NEAR(s.completeness_2mm, 45.0 / 80.0, 0.01);
  EXPECT_DOUBLE_EQ(s.f_score_2mm, FScore(s.precision_2mm, s.completeness_2mm));
  // Without true hair pixels the F-score is undefined.
  const cv::Mat no_hair = cv::Mat::zeros(60, 80, CV_8U);
  EXPECT_TRUE(std::isnan(
      ScoreDepthMap(scene.camera, half, scene.true_depth, no_hair, scene.Index()).f_score_2mm));
}

TEST(DepthErrorMapMm, IsTheDepthDifferenceOnHairPixelsValidInBoth) {
  const PlaneScene scene;
  cv::Mat depth = scene.true_depth + 5e-3;
  depth.at<float>(3, 4) = std::numeric_limits<float>::quiet_NaN();
  cv::Mat hair = scene.true_hair.clone();
  hair.at<uchar>(5, 6) = 0;
  const cv::Mat error = DepthErrorMapMm(depth, scene.true_depth, hair);
  ASSERT_EQ(error.type(), CV_32F);
  EXPECT_NEAR(error.at<float>(10, 10), 5.0f, 1e-3);
  EXPECT_TRUE(std::isnan(error.at<float>(3, 4)));
  EXPECT_TRUE(std::isnan(error.at<float>(5, 6)));
}

TEST(FScore, IsTheHarmonicMeanOfPrecisionAndRecall) {
  EXPECT_DOUBLE_EQ(FScore(0.75, 0.5), 0.6);
  EXPECT_DOUBLE_EQ(FScore(1.0, 1.0), 1.0);
  EXPECT_DOUBLE_EQ(FScore(0.0, 1.0), 0.0);
  EXPECT_DOUBLE_EQ(FScore(0.0, 0.0), 0.0);
  EXPECT_TRUE(std::isnan(FScore(std::nan(""), 0.5)));
  EXPECT_TRUE(std::isnan(FScore(0.5, std::nan(""))));
}

TEST(DirectionErrorsDeg, IsTheUnsignedAngleToTheTangent) {
  constexpr double kMaxAngleError_deg = 1e-4;
  const float c30 = std::cos(M_PI / 6), s30 = std::sin(M_PI / 6);
  const std::vector<Eigen::Vector3f> directions = {
      {1, 0, 0},                                        // 0°
      {c30, s30, 0},                                    // 30°
      {-c30, 0, -s30},                                  // the opposite sign: 30°
      {0, 2, 0},                                        // not unit: 90°
      {0, 0, 0},                                        // none
      {std::numeric_limits<float>::quiet_NaN(), 0, 0},  // none
      {1, 0, 0}};                                       // hit without a tangent
  std::vector<StrandHit> hits(directions.size(), {1e-3, Eigen::Vector3f::UnitX()});
  hits.back().tangent.setZero();
  const std::vector<double> e = DirectionErrorsDeg(directions, hits);
  EXPECT_NEAR(e[0], 0.0, 0.05);  // acos near 1 is ill-conditioned in float
  EXPECT_NEAR(e[1], 30.0, kMaxAngleError_deg);
  EXPECT_NEAR(e[2], 30.0, kMaxAngleError_deg);
  EXPECT_NEAR(e[3], 90.0, kMaxAngleError_deg);
  EXPECT_TRUE(std::isnan(e[4]));
  EXPECT_TRUE(std::isnan(e[5]));
  EXPECT_TRUE(std::isnan(e[6]));
  const DirectionScores s = SummarizeDirectionErrors(e);
  EXPECT_EQ(s.points, 4);
  EXPECT_NEAR(s.median_error_deg, 30.0, kMaxAngleError_deg);
  EXPECT_NEAR(s.p90_error_deg, 90.0, kMaxAngleError_deg);
}

TEST(DirectionErrorMapDeg, ScoresEachPixelsPointAgainstTheStrandThere) {
  const PlaneScene scene;  // strands along world x
  const float c30 = std::cos(M_PI / 6), s30 = std::sin(M_PI / 6);
  cv::Mat direction(60, 80, CV_32FC3, cv::Scalar(c30, 0, s30));
  direction.at<cv::Vec3f>(7, 8) = cv::Vec3f(std::numeric_limits<float>::quiet_NaN(), 0, 0);
  cv::Mat depth = scene.true_depth.clone();
  depth.at<float>(3, 4) = std::numeric_limits<float>::quiet_NaN();
  const cv::Mat error = DirectionErrorMapDeg(scene.camera, depth, direction, scene.Index());
  ASSERT_EQ(error.type(), CV_32F);
  EXPECT_NEAR(error.at<float>(30, 40), 30.0f, 1e-3);
  EXPECT_TRUE(std::isnan(error.at<float>(7, 8)));
  EXPECT_TRUE(std::isnan(error.at<float>(3, 4)));
  EXPECT_EQ(cv::countNonZero(error == error), 80 * 60 - 2);  // NaN != NaN
}

// Two straight strands along x, 1 cm apart, at z = 0.8 m.
StrandDistance TwoStrands() {
  return StrandDistance({{0, 0, 0.8}, {0.02, 0, 0.8}, {0, 0.01, 0.8}, {0.04, 0.01, 0.8}},
                        {{0, 1}, {2, 3}}, kStrandSpacing_m);
}

TEST(ScorePointCloud, KnownOffsetsDirectionsAndAFarTruthPoint) {
  constexpr double kTolerance_mm = 1e-4;
  constexpr double kMaxAngleError_deg = 1e-3;
  const float c30 = std::cos(M_PI / 6), s30 = std::sin(M_PI / 6);
  // 0.5, 1, 1.5 mm above strand 0 and 3 mm above strand 1.
  const std::vector<Eigen::Vector3f> points = {
      {0.002f, 0, 0.8005f}, {0.006f, 0, 0.801f}, {0.010f, 0, 0.8015f}, {0.014f, 0.01f, 0.803f}};
  // 0°, 30°, 60° (opposite sign) and 90° from the strands.
  const std::vector<Eigen::Vector3f> directions = {
      {1, 0, 0}, {c30, s30, 0}, {-s30, 0, -c30}, {0, 0, 1}};
  // 0.5 mm, 1.5 mm, 3 mm and 26 mm from the nearest point.
  const std::vector<Eigen::Vector3f> truth = {
      {0.002f, 0, 0.8f}, {0.010f, 0, 0.8f}, {0.014f, 0.01f, 0.8f}, {0.04f, 0.01f, 0.8f}};
  const CloudScores s = ScorePointCloud(points, directions, truth, TwoStrands());
  EXPECT_EQ(s.points, 4);
  EXPECT_NEAR(s.accuracy_median_mm, 1.5, kTolerance_mm);  // the upper middle value
  EXPECT_NEAR(s.accuracy_p90_mm, 3.0, kTolerance_mm);
  EXPECT_DOUBLE_EQ(s.precision_2mm, 0.75);
  EXPECT_EQ(s.truth_points, 4);
  EXPECT_DOUBLE_EQ(s.completeness_2mm, 0.5);
  EXPECT_DOUBLE_EQ(s.completeness_5mm, 0.75);
  EXPECT_NEAR(s.f_score_2mm, 0.6, 1e-12);
  EXPECT_EQ(s.direction.points, 4);
  EXPECT_NEAR(s.direction.median_error_deg, 60.0, kMaxAngleError_deg);
  EXPECT_NEAR(s.direction.p90_error_deg, 90.0, kMaxAngleError_deg);

  // Without directions, no direction figure; without points, nothing is complete.
  const CloudScores unoriented = ScorePointCloud(points, {}, truth, TwoStrands());
  EXPECT_EQ(unoriented.direction.points, 0);
  EXPECT_TRUE(std::isnan(unoriented.direction.median_error_deg));
  const CloudScores empty = ScorePointCloud({}, {}, truth, TwoStrands());
  EXPECT_TRUE(std::isnan(empty.accuracy_median_mm));
  EXPECT_DOUBLE_EQ(empty.completeness_5mm, 0.0);
  EXPECT_DOUBLE_EQ(empty.f_score_2mm, 0.0);
  EXPECT_TRUE(std::isnan(ScorePointCloud(points, {}, {}, TwoStrands()).f_score_2mm));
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
