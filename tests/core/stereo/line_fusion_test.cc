#include "core/stereo/line_fusion.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "core/util/error.h"
#include "tests/core/stereo/plane_scene.h"
#include "tests/support/thrown.h"

namespace hair4d {
namespace {

using testing::PlaneDepth;
using testing::PlaneRig;
using testing::Thrown;

constexpr int kWidth = 80;
constexpr int kHeight = 60;
constexpr double kFocal_px = 100;
constexpr double kBaseline_m = 0.15;
constexpr double kDepth_m = 0.6;
constexpr double kPi = 3.14159265358979323846;
// Depth change that moves a point by one pixel in a view one baseline away: z² / (f·b).
constexpr double kPixelOfDepth_m = kDepth_m * kDepth_m / (kFocal_px * kBaseline_m);
// The central region of the reference view, which every view sees.
const cv::Rect kCentre(20, 15, 40, 30);
// Kept share of every agreeing view (measured 0.89 to 1.0; the rest is seen by no other
// view: looser tolerances keep no more); kCentre of the reference view: all.
constexpr double kMinKeptShare = 0.85;
// Rejected views keep (measured) nothing.
constexpr double kMaxRejectedKeptShare = 0.01;
// Fused points per reference pixel in the centre (measured 1.0; 4 = one per view).
constexpr double kMinPointsPerPixel = 0.95;
constexpr double kMaxPointsPerPixel = 1.1;
constexpr double kMaxPlaneDistance_m = 1e-5;  // float32 depths, averaged
constexpr double kMaxAngleError_deg = 0.1;

const Eigen::Vector3d kTangent = Eigen::Vector3d(1, 0.3, 0).normalized();

// View k of the plane rig seeing the plane z = kDepth_m, tangent `tangent` everywhere,
// confidence `confidence`.
LineMap PlaneLineMap(const Camera& camera, const Eigen::Vector3d& tangent, float confidence) {
  LineMap map;
  map.camera = camera;
  map.depth_m = PlaneDepth(camera, kDepth_m).depth_m;
  map.direction = cv::Mat(camera.height, camera.width, CV_32FC3,
                          cv::Scalar(tangent.x(), tangent.y(), tangent.z()));
  map.confidence = cv::Mat(camera.height, camera.width, CV_32F, cv::Scalar(confidence));
  return map;
}

// Four views of the plane with parallel tangents; view 2's tangents point the other way
// (the sign means nothing); confidences 0.2, 0.4, 0.6, 0.8.
std::vector<LineMap> PlaneMaps() {
  const std::vector<Camera> cameras = PlaneRig(kWidth, kHeight, kFocal_px, kDepth_m, kBaseline_m);
  std::vector<LineMap> maps;
  for (size_t k = 0; k < cameras.size(); ++k) {
    maps.push_back(PlaneLineMap(cameras[k], k == 2 ? -kTangent : kTangent, 0.2f * (k + 1)));
  }
  return maps;
}

double KeptShare(const cv::Mat& kept, const cv::Rect& region) {
  return static_cast<double>(cv::countNonZero(kept(region))) / region.area();
}

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized())))) * 180 / kPi;
}

TEST(LineFusion, FourViewsOfAPlaneAgreeAndFuseToOnePointPerPixel) {
  const std::vector<LineMap> maps = PlaneMaps();
  LineFusionSummary check;
  const std::vector<cv::Mat> kept = CheckLineConsistency({}, maps, &check);
  ASSERT_EQ(kept.size(), 4u);
  ASSERT_EQ(check.views.size(), 4u);
  const cv::Rect all(0, 0, kWidth, kHeight);
  for (int k = 0; k < 4; ++k) {
    EXPECT_GT(KeptShare(kept[k], all), kMinKeptShare) << "view " << k;
    EXPECT_EQ(check.views[k].line_pixels, kWidth * kHeight);
    EXPECT_EQ(check.views[k].kept_pixels, cv::countNonZero(kept[k]));
    EXPECT_EQ(check.views[k].rejected_pixels, kWidth * kHeight - check.views[k].kept_pixels);
  }
  EXPECT_EQ(KeptShare(kept[0], kCentre), 1.0);

  LineFusionSummary summary;
  const OrientedPoints points = FuseLineMaps({}, maps, &summary);
  ASSERT_EQ(points.size(), summary.points);
  ASSERT_EQ(points.directions.size(), points.positions.size());
  ASSERT_EQ(points.confidence.size(), points.positions.size());
  ASSERT_EQ(points.view.size(), points.positions.size());
  int fused = 0, total_kept = 0;
  for (const LineViewSummary& view : summary.views) {
    fused += view.fused_points;
    total_kept += view.kept_pixels;
  }
  EXPECT_EQ(fused, points.size());
  EXPECT_LT(points.size(), total_kept / 2);  // far from one point per view and pixel
  EXPECT_EQ(summary.views[0].fused_points, summary.views[0].kept_pixels);

  int in_centre = 0;
  double centre_confidence = 0;
  for (int k = 0; k < points.size(); ++k) {
    const Eigen::Vector3d position = points.positions[k].cast<double>();
    EXPECT_NEAR(position.z(), kDepth_m, kMaxPlaneDistance_m) << k;
    EXPECT_LT(AngleDeg(points.directions[k].cast<double>(), kTangent), kMaxAngleError_deg) << k;
    EXPECT_NEAR(points.directions[k].norm(), 1.0f, 1e-5f);
    EXPECT_GE(points.confidence[k], 0.2f - 1e-6f);
    EXPECT_LE(points.confidence[k], 0.8f + 1e-6f);
    const auto pixel = maps[0].camera.Project(position);
    if (pixel && kCentre.contains(cv::Point(static_cast<int>(std::lround(pixel->x())),
                                            static_cast<int>(std::lround(pixel->y()))))) {
      ++in_centre;
      centre_confidence += points.confidence[k];
    }
  }
  EXPECT_GE(in_centre, kMinPointsPerPixel * kCentre.area());
  EXPECT_LE(in_centre, kMaxPointsPerPixel * kCentre.area());
  // A central point holds a pixel of each view: mean confidence 0.5.
  EXPECT_NEAR(centre_confidence / in_centre, 0.5, 0.02);
}

TEST(LineFusion, ViewWithOffsetDepthIsRejectedWhileOthersAgree) {
  std::vector<LineMap> maps = PlaneMaps();
  maps[1].depth_m += 12 * kPixelOfDepth_m;  // three times the default round-trip threshold
  LineFusionSummary summary;
  const std::vector<cv::Mat> kept = CheckLineConsistency({}, maps, &summary);
  const cv::Rect all(0, 0, kWidth, kHeight);
  EXPECT_LT(KeptShare(kept[1], all), kMaxRejectedKeptShare);
  EXPECT_GT(summary.views[1].rejected_pixels, (1 - kMaxRejectedKeptShare) * kWidth * kHeight);
  for (int k : {0, 2, 3}) EXPECT_GT(KeptShare(kept[k], all), kMinKeptShare) << "view " << k;
  EXPECT_EQ(KeptShare(kept[0], kCentre), 1.0);
}

TEST(LineFusion, ViewWithDirectionsRotated40DegreesIsRejected) {
  std::vector<LineMap> maps = PlaneMaps();
  const Eigen::Vector3d rotated =
      Eigen::AngleAxisd(40 * kPi / 180, Eigen::Vector3d::UnitZ()) * kTangent;  // still in the plane
  maps[3] = PlaneLineMap(maps[3].camera, rotated, 0.8f);
  const std::vector<cv::Mat> kept = CheckLineConsistency({}, maps);
  const cv::Rect all(0, 0, kWidth, kHeight);
  EXPECT_LT(KeptShare(kept[3], all), kMaxRejectedKeptShare);
  for (int k : {0, 1, 2}) EXPECT_GT(KeptShare(kept[k], all), kMinKeptShare) << "view " << k;

  // 40° passes a 45° threshold.
  LineConsistencyOptions wide;
  wide.max_angle_deg = 45;
  EXPECT_GT(KeptShare(CheckLineConsistency(wide, maps)[3], all), kMinKeptShare);
}

TEST(LineFusion, MinAgreeingViewsCountsTheAgreeingViews) {
  std::vector<LineMap> maps = PlaneMaps();
  const Eigen::Vector3d rotated =
      Eigen::AngleAxisd(40 * kPi / 180, Eigen::Vector3d::UnitZ()) * kTangent;
  maps[3] = PlaneLineMap(maps[3].camera, rotated, 0.8f);
  LineConsistencyOptions options;
  options.min_agreeing_views = 2;  // views 0-2 have two agreeing views each
  EXPECT_EQ(KeptShare(CheckLineConsistency(options, maps)[0], kCentre), 1.0);
  options.min_agreeing_views = 3;  // ... not three
  EXPECT_EQ(KeptShare(CheckLineConsistency(options, maps)[0], kCentre), 0.0);
}

TEST(LineFusion, SingleViewKeepsNothing) {
  const std::vector<LineMap> maps = {PlaneMaps()[0]};
  LineFusionSummary summary;
  const OrientedPoints points = FuseLineMaps({}, maps, &summary);
  EXPECT_EQ(points.size(), 0);
  ASSERT_EQ(summary.views.size(), 1u);
  EXPECT_EQ(summary.views[0].line_pixels, kWidth * kHeight);
  EXPECT_EQ(summary.views[0].kept_pixels, 0);
  EXPECT_EQ(summary.views[0].rejected_pixels, kWidth * kHeight);
  EXPECT_EQ(summary.points, 0);
}

TEST(LineFusion, EmptyMapIsSkipped) {
  std::vector<LineMap> maps = PlaneMaps();
  maps[2] = LineMap{maps[2].camera, cv::Mat(), cv::Mat(), cv::Mat()};
  LineFusionSummary summary;
  const OrientedPoints points = FuseLineMaps({}, maps, &summary);
  EXPECT_EQ(summary.views[2].line_pixels, 0);
  EXPECT_EQ(summary.views[2].kept_pixels, 0);
  EXPECT_EQ(summary.views[2].fused_points, 0);
  EXPECT_GT(summary.views[0].kept_pixels, kMinKeptShare * kWidth * kHeight);
  for (int view : points.view) EXPECT_NE(view, 2);
  EXPECT_GT(points.size(), 0);

  const std::vector<LineMap> only_one = {maps[0], maps[2]};
  EXPECT_EQ(FuseLineMaps({}, only_one).size(), 0);
}

TEST(LineFusion, SameResultWithOneAndTwoThreads) {
  std::vector<LineMap> maps = PlaneMaps();
  // Some structure: a hole in view 1, a depth step in view 3.
  maps[1].depth_m(cv::Rect(30, 20, 15, 10)).setTo(std::nanf(""));
  maps[3].depth_m(cv::Rect(0, 0, 40, 60)) += 0.05;
  LineConsistencyOptions one, two;
  one.num_threads = 1;
  two.num_threads = 2;
  const OrientedPoints a = FuseLineMaps(one, maps);
  const OrientedPoints b = FuseLineMaps(two, maps);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GT(a.size(), 0);
  for (int k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a.positions[k], b.positions[k]) << k;
    ASSERT_EQ(a.directions[k], b.directions[k]) << k;
    ASSERT_EQ(a.confidence[k], b.confidence[k]) << k;
    ASSERT_EQ(a.view[k], b.view[k]) << k;
  }
}

TEST(LineFusion, MapOfWrongTypeOrSizeIsMismatchErrorNamingMapAndField) {
  std::vector<LineMap> maps = PlaneMaps();
  maps[1].direction = cv::Mat(kHeight, kWidth, CV_32F, cv::Scalar(0));
  EXPECT_EQ(Thrown<MismatchError>([&] { FuseLineMaps({}, maps); }),
            "line map 1 (left).direction: CV_32FC1 80x60, expected CV_32FC3 80x60 (the "
            "camera's size)");
  maps = PlaneMaps();
  maps[2].confidence = cv::Mat();
  EXPECT_EQ(Thrown<MismatchError>([&] { CheckLineConsistency({}, maps); }),
            "line map 2 (right).confidence: empty, expected CV_32FC1 80x60 (the camera's size)");
  maps = PlaneMaps();
  maps[0].depth_m = maps[0].depth_m(cv::Rect(0, 0, 40, 30)).clone();
  EXPECT_EQ(Thrown<MismatchError>([&] { FuseLineMaps({}, maps); }),
            "line map 0 (ref).depth_m: CV_32FC1 40x30, expected CV_32FC1 80x60 (the camera's "
            "size)");
}

void ExpectOptionsError(const LineConsistencyOptions& options, const std::string& field,
                        const std::string& value, const std::string& rule) {
  EXPECT_EQ(Thrown<OptionsError>([&] { options.Validate(); }),
            "LineConsistencyOptions." + field + ": value " + value + " violates rule: " + rule);
}

TEST(LineConsistencyOptions, ValidateNamesFieldValueAndRule) {
  LineConsistencyOptions o;
  EXPECT_NO_THROW(o.Validate());
  o.max_reprojection_px = 0;
  ExpectOptionsError(o, "max_reprojection_px", "0", "must be in (0, 10]");
  o = {};
  o.max_relative_depth = 0.75;
  ExpectOptionsError(o, "max_relative_depth", "0.75", "must be in (0, 0.5]");
  o = {};
  o.max_angle_deg = 91;
  ExpectOptionsError(o, "max_angle_deg", "91", "must be in (0, 90]");
  o = {};
  o.min_agreeing_views = 0;
  ExpectOptionsError(o, "min_agreeing_views", "0", "must be in [1, 16]");
  o = {};
  o.num_threads = 0;
  ExpectOptionsError(o, "num_threads", "0", "must be in [1, 64]");
  o = {};
  o.max_angle_deg = std::nan("");
  EXPECT_THROW(o.Validate(), OptionsError);
  // The compute functions validate too.
  EXPECT_THROW(FuseLineMaps(o, PlaneMaps()), OptionsError);
}

}  // namespace
}  // namespace hair4d
