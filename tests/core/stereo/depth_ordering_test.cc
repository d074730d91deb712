// The depth-ordering tests (core/stereo/depth_ordering.h) on a plane seen by the four
// cameras of PlaneRig: points in front of another view's surface are dropped by the
// free-space check, points behind it by the occlusion check, and occluded predictions get
// their band widened to the occluding surface.
#include "core/stereo/depth_ordering.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/stereo/support_maps.h"
#include "core/util/error.h"
#include "tests/core/stereo/plane_scene.h"

namespace hair4d {
namespace {

using testing::KeptShare;
using testing::PlaneDepth;
using testing::PlaneRig;

constexpr int kWidth = 200;
constexpr int kHeight = 150;
constexpr double kFocal_px = 320;
constexpr double kBaseline_m = 0.15;
constexpr double kDepth_m = 0.6;

TEST(FreeSpace, DropsPointsInFrontOfAnotherViewsSurfaceAndKeepsPointsBehindIt) {
  const std::vector<Camera> cameras = PlaneRig(kWidth, kHeight, kFocal_px, kDepth_m, kBaseline_m);
  const DepthMap left = PlaneDepth(cameras[1], kDepth_m);
  const DepthMap right = PlaneDepth(cameras[2], kDepth_m);
  DepthMap depth = PlaneDepth(cameras[0], kDepth_m);
  const cv::Rect in_front(40, 40, 40, 70), behind(120, 40, 40, 70);
  depth.depth_m(in_front).setTo(kDepth_m - 0.1);  // would hide the plane from both views
  depth.depth_m(behind).setTo(kDepth_m + 0.1);    // hidden by the plane: not a contradiction
  FreeSpaceOptions options;                       // 60 mm, one view
  FreeSpaceSummary summary = CheckFreeSpace(options, {&left, &right}, &depth);
  EXPECT_EQ(summary.checked_pixels, kWidth * kHeight);
  EXPECT_EQ(KeptShare(depth, in_front), 0.0);
  EXPECT_EQ(KeptShare(depth, behind), 1.0);
  EXPECT_EQ(KeptShare(depth, cv::Rect(0, 0, kWidth, 30)), 1.0);  // on the plane
  EXPECT_EQ(summary.dropped_pixels, in_front.area());

  // A gap larger than the 100 mm offset keeps everything.
  depth.depth_m(in_front).setTo(kDepth_m - 0.1);
  depth.confidence.setTo(1);
  options.min_gap_m = 0.15;
  summary = CheckFreeSpace(options, {&left, &right}, &depth);
  EXPECT_EQ(summary.dropped_pixels, 0);

  // Three violated views required but only two maps: nothing is dropped.
  options = {};
  options.min_violated_views = 3;
  EXPECT_EQ(CheckFreeSpace(options, {&left, &right}, &depth).dropped_pixels, 0);
  EXPECT_THROW(CheckFreeSpace({}, {&depth}, &depth), MismatchError);
  options.min_gap_m = -1;
  EXPECT_THROW(CheckFreeSpace(options, {&left}, &depth), OptionsError);
}

TEST(Occlusion, DropsPointsBehindOtherViewsSurfacesAndKeepsPointsInFrontOfThem) {
  const std::vector<Camera> cameras = PlaneRig(kWidth, kHeight, kFocal_px, kDepth_m, kBaseline_m);
  const DepthMap left = PlaneDepth(cameras[1], kDepth_m);
  const DepthMap right = PlaneDepth(cameras[2], kDepth_m);
  DepthMap depth = PlaneDepth(cameras[0], kDepth_m);
  const cv::Rect in_front(40, 40, 40, 70), behind(120, 40, 40, 70);
  depth.depth_m(in_front).setTo(kDepth_m - 0.1);  // hides the plane: not this test's business
  depth.depth_m(behind).setTo(kDepth_m + 0.1);    // both views see the plane on these rays
  const cv::Mat original = depth.depth_m.clone();
  OcclusionOptions options;  // 40 mm, two views
  cv::Mat nearest;
  const cv::Mat count =
      CountOccludingViews(options, cameras[0], depth.depth_m, {&left, &right}, &nearest);
  EXPECT_EQ(cv::countNonZero(count(behind) == 2), behind.area());
  // The nearest occluding point is on the plane; no occluder anywhere else.
  EXPECT_EQ(cv::countNonZero(cv::abs(nearest(behind) - kDepth_m) < 1e-4), behind.area());
  EXPECT_EQ(cv::countNonZero(nearest == nearest), behind.area());
  EXPECT_EQ(cv::countNonZero(count(in_front)), 0);
  EXPECT_EQ(cv::countNonZero(count(cv::Rect(0, 0, kWidth, 30))), 0);  // on the plane

  OcclusionSummary summary = CheckOcclusion(options, {&left, &right}, &depth);
  EXPECT_EQ(summary.checked_pixels, kWidth * kHeight);
  EXPECT_EQ(summary.dropped_pixels, behind.area());
  EXPECT_EQ(KeptShare(depth, behind), 0.0);
  EXPECT_EQ(KeptShare(depth, in_front), 1.0);

  // One occluding map is not enough for two views; it is for one.
  DepthMap hole = right;
  hole.depth_m.setTo(std::numeric_limits<float>::quiet_NaN());
  depth.depth_m = original.clone();
  EXPECT_EQ(CheckOcclusion(options, {&left, &hole}, &depth).dropped_pixels, 0);
  options.min_views = 1;
  EXPECT_EQ(CheckOcclusion(options, {&left, &hole}, &depth).dropped_pixels, behind.area());
  // A gap larger than the 100 mm offset keeps everything.
  depth.depth_m = original.clone();
  options.min_gap_m = 0.15;
  EXPECT_EQ(CheckOcclusion(options, {&left, &right}, &depth).dropped_pixels, 0);

  EXPECT_THROW(CheckOcclusion({}, {&depth}, &depth), MismatchError);
  EXPECT_THROW(CountOccludingViews({}, cameras[0], cv::Mat(10, 10, CV_32F), {&left}),
               MismatchError);
}

TEST(Occlusion, SplatRadiusCoversTheReferencePixelsOfACoarserMap) {
  // The other view's map at half resolution: its points land on every other reference
  // pixel, so without a splat radius about three in four pixels see no point at all.
  const std::vector<Camera> cameras = PlaneRig(kWidth, kHeight, kFocal_px, kDepth_m, kBaseline_m);
  const DepthMap coarse = PlaneDepth(DownsampledCamera(cameras[1], 1), kDepth_m);
  cv::Mat behind(kHeight, kWidth, CV_32F, cv::Scalar(kDepth_m + 0.1));
  const cv::Rect inner(80, 40, 40, 70);
  OcclusionOptions options;
  options.min_views = 1;
  options.splat_radius_px = 0;
  const int sparse =
      cv::countNonZero(CountOccludingViews(options, cameras[0], behind, {&coarse})(inner));
  options.splat_radius_px = 1;
  const int dense =
      cv::countNonZero(CountOccludingViews(options, cameras[0], behind, {&coarse})(inner));
  EXPECT_LT(sparse, inner.area() / 2);
  EXPECT_EQ(dense, inner.area());
}

TEST(Occlusion, WidensOccludedPredictionsToTheNearestOccludingPoint) {
  const std::vector<Camera> cameras = PlaneRig(kWidth, kHeight, kFocal_px, kDepth_m, kBaseline_m);
  const DepthMap left = PlaneDepth(cameras[1], kDepth_m);
  const DepthMap right = PlaneDepth(cameras[2], kDepth_m);
  DepthPrediction prediction;
  prediction.depth_m = PlaneDepth(cameras[0], kDepth_m).depth_m;
  const cv::Rect behind(120, 40, 40, 70);
  prediction.depth_m(behind).setTo(kDepth_m + 0.1);
  prediction.near_m = prediction.depth_m - 0.005;
  prediction.far_m = prediction.depth_m + 0.005;
  const DepthPrediction original{prediction.depth_m.clone(), prediction.near_m.clone(),
                                 prediction.far_m.clone()};
  EXPECT_EQ(WidenOccludedPrediction({}, cameras[0], {&left, &right}, &prediction), behind.area());
  // The depth and the far end stay; the near end of the hidden pixels moves to the plane
  // the other views see (reference depth kDepth_m: the plane is fronto-parallel to it).
  EXPECT_EQ(cv::countNonZero(prediction.depth_m != original.depth_m), 0);
  EXPECT_EQ(cv::countNonZero(prediction.far_m != original.far_m), 0);
  cv::Mat moved = prediction.near_m != original.near_m;
  EXPECT_EQ(cv::countNonZero(moved), behind.area());
  EXPECT_EQ(cv::countNonZero(moved(behind)), behind.area());
  double lo = 0, hi = 0;
  cv::minMaxLoc(prediction.near_m(behind), &lo, &hi);
  EXPECT_NEAR(lo, kDepth_m, 1e-4);
  EXPECT_NEAR(hi, kDepth_m, 1e-4);
  DepthPrediction empty;
  EXPECT_EQ(WidenOccludedPrediction({}, cameras[0], {&left}, &empty), 0);
}

TEST(FreeSpaceOptions, ValidateNamesFieldValueAndRule) {
  FreeSpaceOptions o;
  EXPECT_NO_THROW(o.Validate());
  o.min_gap_m = 0;
  try {
    o.Validate();
    FAIL() << "expected OptionsError";
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find("FreeSpaceOptions.min_gap_m"), std::string::npos)
        << e.what();
  }
  o = {};
  o.min_violated_views = 0;
  try {
    o.Validate();
    FAIL() << "expected OptionsError";
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find("FreeSpaceOptions.min_violated_views"), std::string::npos)
        << e.what();
  }
}

// A pixel deeper than its own neighbourhood's near envelope sees hair through a gap; a pixel
// on its own view's surface, flat or tilted, is not behind it.
TEST(OwnEnvelope, MarksAPatchSeenThroughAGapAndNotAPlaneFlatOrTilted) {
  cv::Mat depth(kHeight, kWidth, CV_32F, cv::Scalar(kDepth_m));
  const cv::Rect deep(80, 60, 12, 12), shallow(140, 60, 12, 12);
  depth(deep).setTo(kDepth_m + 0.03);
  depth(shallow).setTo(kDepth_m + 0.005);
  const cv::Rect none(20, 20, 10, 10);
  depth(none).setTo(std::numeric_limits<float>::quiet_NaN());
  const cv::Mat behind = BehindOwnEnvelope(depth, 0.01);
  ASSERT_EQ(behind.type(), CV_8U);
  EXPECT_EQ(cv::countNonZero(behind(deep)), deep.area());
  EXPECT_EQ(cv::countNonZero(behind), deep.area());  // not the 5 mm patch, the plane or NaN
  EXPECT_EQ(cv::countNonZero(BehindOwnEnvelope(depth, 0.04)), 0);

  // A tilted plane, 0.8 mm deeper a pixel: its envelope (the 30th percentile of ±20 px) is
  // about 10 px nearer, 8 mm, less than the gap. Within 20 px of the deep edge the window
  // is one-sided and the envelope nearer still: there the ramp is marked.
  cv::Mat tilted(kHeight, kWidth, CV_32F);
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) tilted.at<float>(y, x) = kDepth_m + 0.0008f * x;
  }
  const cv::Mat ramp = BehindOwnEnvelope(tilted, 0.01);
  EXPECT_EQ(cv::countNonZero(ramp(cv::Rect(0, 0, kWidth - 20, kHeight))), 0);
  EXPECT_GT(cv::countNonZero(ramp), 0);

  // Too few neighbours to know the envelope: an isolated pixel is never marked.
  cv::Mat lone(kHeight, kWidth, CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  lone.at<float>(50, 50) = kDepth_m;
  EXPECT_EQ(cv::countNonZero(BehindOwnEnvelope(lone, 0.01)), 0);
  EXPECT_THROW(BehindOwnEnvelope(depth, 0), OptionsError);
  EXPECT_THROW(BehindOwnEnvelope(cv::Mat(10, 10, CV_64F), 0.01), MismatchError);
}

TEST(OcclusionOptions, ValidateNamesFieldValueAndRule) {
  const auto expect_error = [](const OcclusionOptions& o, const std::string& field,
                               const std::string& value) {
    try {
      o.Validate();
      FAIL() << "expected OptionsError for " << field;
    } catch (const OptionsError& e) {
      EXPECT_NE(std::string(e.what()).find("OcclusionOptions." + field), std::string::npos)
          << e.what();
      EXPECT_NE(std::string(e.what()).find(value), std::string::npos) << e.what();
    }
  };
  OcclusionOptions o;
  EXPECT_NO_THROW(o.Validate());
  o.min_gap_m = 0;
  expect_error(o, "min_gap_m", "0");
  o = {};
  o.min_views = 17;
  expect_error(o, "min_views", "17");
  o = {};
  o.splat_radius_px = 9;
  expect_error(o, "splat_radius_px", "9");
}

}  // namespace
}  // namespace hair4d
