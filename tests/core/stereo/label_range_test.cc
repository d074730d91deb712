#include "core/stereo/label_range.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "core/util/error.h"
#include "tests/core/stereo/plane_scene.h"

namespace hair4d {
namespace {

using testing::PlaneRig;

constexpr int kWidth = 160;
constexpr int kHeight = 120;
constexpr double kFocal_px = 250;
constexpr double kBaseline_m = 0.15;
constexpr double kDepth_m = 0.6;
constexpr double kDiscRadius_m = 0.06;

// Masks of a disc of radius kDiscRadius_m on the plane z = kDepth_m, centred
// on the reference axis, in every camera of the rig.
std::vector<cv::Mat> DiscMasks(const std::vector<Camera>& cameras) {
  std::vector<cv::Mat> masks;
  for (const Camera& camera : cameras) {
    cv::Mat mask = cv::Mat::zeros(camera.height, camera.width, CV_8U);
    const Eigen::Vector3d centre = camera.Center();
    for (int y = 0; y < camera.height; ++y) {
      for (int x = 0; x < camera.width; ++x) {
        const Eigen::Vector3d ray =
            camera.R.transpose() *
            Eigen::Vector3d((x - camera.cx) / camera.fx, (y - camera.cy) / camera.fy, 1.0);
        const double lambda = (kDepth_m - centre.z()) / ray.z();
        const Eigen::Vector3d point = centre + lambda * ray;
        if (lambda > 0 && std::hypot(point.x(), point.y()) < kDiscRadius_m) {
          mask.at<uchar>(y, x) = 255;
        }
      }
    }
    masks.push_back(mask);
  }
  return masks;
}

TEST(LabelCount, FollowsFocalBaselineAndInverseDepthSpan) {
  const std::vector<Camera> rig = PlaneRig(kWidth, kHeight, kFocal_px, kDepth_m, kBaseline_m);
  LabelRangeOptions options;
  const DepthRange range{0.5, 0.8};
  // Widest baseline: camera 2 at (0.15, 0, 0.02).
  const double baseline = std::hypot(kBaseline_m, 0.02);
  const int expected = static_cast<int>(std::ceil(kFocal_px * baseline * (1 / 0.5 - 1 / 0.8))) + 1;
  EXPECT_EQ(LabelCount(rig, 0, range, options), expected);
  options.max_labels = 10;
  EXPECT_EQ(LabelCount(rig, 0, range, options), 10);
  options = {};
  options.adjacent_views = {3};  // shorter baseline, fewer labels
  EXPECT_LT(LabelCount(rig, 0, range, options), expected);
  EXPECT_EQ(LabelCount(rig, 0, DepthRange{0.6, 0.6000001}, LabelRangeOptions{}), 2);
}

TEST(LabelsForRange, CoversTheRangeInInverseDepth) {
  const std::vector<Camera> rig = PlaneRig(kWidth, kHeight, kFocal_px, kDepth_m, kBaseline_m);
  const DepthLabels labels = LabelsForRange(rig, 0, DepthRange{0.5, 0.8}, LabelRangeOptions{});
  EXPECT_DOUBLE_EQ(labels.Depth(0), 0.5);
  EXPECT_NEAR(labels.Depth(labels.count - 1), 0.8, 1e-12);
  EXPECT_LE(labels.count, 128);
  try {
    LabelsForRange(rig, 0, DepthRange{0.8, 0.5}, LabelRangeOptions{});
    FAIL();
  } catch (const MismatchError& e) {
    EXPECT_NE(std::string(e.what()).find("depth range"), std::string::npos) << e.what();
  }
}

TEST(VisualHullDepthRange, ContainsTheTrueDepth) {
  const std::vector<Camera> rig = PlaneRig(kWidth, kHeight, kFocal_px, kDepth_m, kBaseline_m);
  const std::vector<cv::Mat> masks = DiscMasks(rig);
  for (int missed : {0, 1}) {
    LabelRangeOptions options;
    options.max_missed_views = missed;
    const std::optional<DepthRange> range = VisualHullDepthRange(rig, masks, 0, options);
    ASSERT_TRUE(range.has_value());
    EXPECT_LT(range->depth_min_m, kDepth_m);
    EXPECT_GT(range->depth_max_m, kDepth_m);
    // The hull of a flat disc is bounded: much tighter than the [0.1, 5] m search.
    std::cout << "hull range, " << missed << " missed views allowed: [" << range->depth_min_m
              << ", " << range->depth_max_m << "] m\n";
    EXPECT_GT(range->depth_min_m, 0.3);
    EXPECT_LT(range->depth_max_m, missed == 0 ? 1.5 : 2.5);
  }
  // Requiring every mask gives a range no wider than allowing one miss.
  LabelRangeOptions strict, loose;
  strict.max_missed_views = 0;
  loose.max_missed_views = 1;
  const DepthRange a = *VisualHullDepthRange(rig, masks, 0, strict);
  const DepthRange b = *VisualHullDepthRange(rig, masks, 0, loose);
  EXPECT_GE(a.depth_min_m, b.depth_min_m);
  EXPECT_LE(a.depth_max_m, b.depth_max_m);
}

TEST(VisualHullDepthRange, IsTheSameForAnyNumberOfThreads) {
  const std::vector<Camera> rig = PlaneRig(kWidth, kHeight, kFocal_px, kDepth_m, kBaseline_m);
  std::vector<cv::Mat> masks = DiscMasks(rig);
  // The reference sees two thin strips: one near the axis, whose rays leave the other
  // views' discs soon, and one near the bottom, inside the lower half of every other
  // mask for much longer. The range's ends come from the bottom strip's row; with
  // 2 or 3 workers that row and the axis strip's go to different workers.
  masks[0].setTo(0);
  cv::rectangle(masks[0], cv::Rect(70, 56, 20, 2), cv::Scalar(255), cv::FILLED);
  LabelRangeOptions options;
  options.num_threads = 1;
  const DepthRange axis = *VisualHullDepthRange(rig, masks, 0, options);
  cv::rectangle(masks[0], cv::Rect(10, kHeight - 10, 20, 2), cv::Scalar(255), cv::FILLED);
  for (size_t i = 1; i < masks.size(); ++i) {
    cv::rectangle(masks[i], cv::Rect(0, kHeight / 2 + 10, kWidth, kHeight / 2 - 10),
                  cv::Scalar(255), cv::FILLED);
  }
  const DepthRange both = *VisualHullDepthRange(rig, masks, 0, options);
  std::cout << "axis strip [" << axis.depth_min_m << ", " << axis.depth_max_m
            << "] m, both strips [" << both.depth_min_m << ", " << both.depth_max_m << "] m\n";
  EXPECT_GT(both.depth_max_m - both.depth_min_m, 1.5 * (axis.depth_max_m - axis.depth_min_m));
  for (int threads : {2, 3, 5}) {
    options.num_threads = threads;
    const DepthRange many = *VisualHullDepthRange(rig, masks, 0, options);
    EXPECT_EQ(many.depth_min_m, both.depth_min_m) << threads << " threads";
    EXPECT_EQ(many.depth_max_m, both.depth_max_m) << threads << " threads";
  }
}

TEST(VisualHullDepthRange, NoHairGivesNoRange) {
  const std::vector<Camera> rig = PlaneRig(kWidth, kHeight, kFocal_px, kDepth_m, kBaseline_m);
  std::vector<cv::Mat> masks = DiscMasks(rig);
  masks[0].setTo(0);
  EXPECT_FALSE(VisualHullDepthRange(rig, masks, 0, LabelRangeOptions{}).has_value());
  // Masks that cannot agree: the other views see hair far from the disc.
  masks = DiscMasks(rig);
  for (int j = 1; j < 4; ++j) {
    masks[j].setTo(0);
    masks[j](cv::Rect(0, 0, 5, 5)).setTo(255);
  }
  LabelRangeOptions options;
  options.search_depth_max_m = 2.0;
  EXPECT_FALSE(VisualHullDepthRange(rig, masks, 0, options).has_value());
}

TEST(VisualHullDepthRange, RejectsMismatchedMasks) {
  const std::vector<Camera> rig = PlaneRig(kWidth, kHeight, kFocal_px, kDepth_m, kBaseline_m);
  std::vector<cv::Mat> masks = DiscMasks(rig);
  masks.pop_back();
  EXPECT_THROW(VisualHullDepthRange(rig, masks, 0, LabelRangeOptions{}), MismatchError);
  masks = DiscMasks(rig);
  masks[2] = cv::Mat::zeros(10, 10, CV_8U);
  try {
    VisualHullDepthRange(rig, masks, 0, LabelRangeOptions{});
    FAIL();
  } catch (const MismatchError& e) {
    EXPECT_NE(std::string(e.what()).find("visual hull mask 2"), std::string::npos) << e.what();
  }
}

TEST(AdjacentViews, DefaultsToAllOthersAndChecksIndices) {
  EXPECT_EQ(AdjacentViews(4, 2, {}), (std::vector<int>{0, 1, 3}));
  EXPECT_EQ(AdjacentViews(4, 0, {3, 1}), (std::vector<int>{3, 1}));
  EXPECT_THROW(AdjacentViews(4, 0, {0}), MismatchError);
  EXPECT_THROW(AdjacentViews(4, 0, {4}), MismatchError);
  EXPECT_THROW(AdjacentViews(4, 5, {}), MismatchError);
  EXPECT_THROW(AdjacentViews(1, 0, {}), MismatchError);
}

TEST(LabelRangeOptions, ValidateNamesFieldValueAndRule) {
  LabelRangeOptions o;
  EXPECT_NO_THROW(o.Validate());
  auto expect = [](const LabelRangeOptions& options, const std::string& field,
                   const std::string& value) {
    try {
      options.Validate();
      FAIL() << field;
    } catch (const OptionsError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(value), std::string::npos) << e.what();
    }
  };
  o.max_labels = 1;
  expect(o, "max_labels", "1");
  o = {};
  o.search_depth_min_m = 0;
  expect(o, "search_depth_min_m", "0");
  o = {};
  o.search_depth_max_m = 0.05;
  expect(o, "search_depth_max_m", "0.05");
  o = {};
  o.num_depth_samples = 4;
  expect(o, "num_depth_samples", "4");
  o = {};
  o.max_missed_views = -1;
  expect(o, "max_missed_views", "-1");
  o = {};
  o.pixel_stride = 0;
  expect(o, "pixel_stride", "0");
  o = {};
  o.margin_m = 2;
  expect(o, "margin_m", "2");
  o = {};
  o.num_threads = 0;
  expect(o, "num_threads", "0");
}

}  // namespace
}  // namespace hair4d
