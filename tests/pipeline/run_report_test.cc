// The C++ half of the run report (pipeline/run_report.h): which frames get pictures, and the
// depth maps' colour pictures. The page itself is checked end to end in
// tests/apps/report_test.cc.
#include "pipeline/run_report.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "core/util/error.h"
#include "tests/support/thrown.h"

namespace hair4d {
namespace {

constexpr double kRangeTolerance_m = 1e-6;

TEST(ChooseReportFrames, FirstMiddleAndLast) {
  EXPECT_EQ(ChooseReportFrames({0, 1, 2, 3, 4, 5, 6, 7, 8, 9}, 3), (std::vector<int>{0, 5, 9}));
  EXPECT_EQ(ChooseReportFrames({10, 11, 12, 13, 14}, 3), (std::vector<int>{10, 12, 14}));
  EXPECT_EQ(ChooseReportFrames({3, 4, 5, 6}, 2), (std::vector<int>{3, 6}));
}

TEST(ChooseReportFrames, AllWhenFewAndTheFirstForOne) {
  EXPECT_EQ(ChooseReportFrames({2, 7}, 3), (std::vector<int>{2, 7}));
  EXPECT_EQ(ChooseReportFrames({}, 3), std::vector<int>{});
  EXPECT_EQ(ChooseReportFrames({4, 5, 6}, 1), std::vector<int>{4});
}

TEST(ChooseReportFrames, DistinctAscendingAndEvenlySpaced) {
  std::vector<int> frames;
  for (int f = 0; f < 100; ++f) frames.push_back(f);
  const std::vector<int> chosen = ChooseReportFrames(frames, 5);
  EXPECT_EQ(chosen, (std::vector<int>{0, 25, 50, 74, 99}));  // round(k * 99 / 4)
}

TEST(ColourDepthMap, NearIsBlueFarIsRedInvalidIsBlack) {
  cv::Mat depth(2, 4, CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  depth.at<float>(0, 0) = 0.5f;  // nearest
  depth.at<float>(0, 1) = 0.75f;
  depth.at<float>(0, 2) = 1.0f;  // farthest
  depth.at<float>(1, 0) = 0.0f;  // not a depth
  double min_m = 0, max_m = 0;
  const cv::Mat picture = ColourDepthMap(depth, &min_m, &max_m);
  ASSERT_EQ(picture.type(), CV_8UC3);
  ASSERT_EQ(picture.size(), depth.size());
  EXPECT_NEAR(min_m, 0.5, kRangeTolerance_m);
  EXPECT_NEAR(max_m, 1.0, kRangeTolerance_m);
  const cv::Vec3b near = picture.at<cv::Vec3b>(0, 0), far = picture.at<cv::Vec3b>(0, 2);
  EXPECT_GT(near[0], near[2]);  // BGR: more blue than red
  EXPECT_GT(far[2], far[0]);    // more red than blue
  for (int x = 0; x < 4; ++x) EXPECT_EQ(picture.at<cv::Vec3b>(1, x), cv::Vec3b(0, 0, 0)) << x;
  EXPECT_EQ(picture.at<cv::Vec3b>(0, 3), cv::Vec3b(0, 0, 0));
}

TEST(ColourDepthMap, NoValidPixelIsBlackWithoutARange) {
  const cv::Mat depth(3, 3, CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  double min_m = 0, max_m = 0;
  const cv::Mat picture = ColourDepthMap(depth, &min_m, &max_m);
  EXPECT_TRUE(std::isnan(min_m));
  EXPECT_TRUE(std::isnan(max_m));
  EXPECT_EQ(cv::countNonZero(picture.reshape(1)), 0);
}

TEST(ReportOptions, ThumbnailFramesOutOfRangeIsNamed) {
  ReportOptions options;
  options.thumbnail_frames = 0;
  EXPECT_EQ(testing::Thrown<OptionsError>([&] { options.Validate(); }),
            "ReportOptions.thumbnail_frames: value 0 violates rule: in [1, 100]");
}

}  // namespace
}  // namespace hair4d
