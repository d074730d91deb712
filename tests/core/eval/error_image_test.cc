#include "core/eval/error_image.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <opencv2/imgproc.hpp>

namespace hair4d {
namespace {

// The turbo colour of 8-bit level `level`.
cv::Vec3b Turbo(int level) {
  cv::Mat one(1, 1, CV_8U, cv::Scalar(level)), colour;
  cv::applyColorMap(one, colour, cv::COLORMAP_TURBO);
  return colour.at<cv::Vec3b>(0, 0);
}

// Whether some pixel of `region` has colour `c`.
bool Holds(const cv::Mat& region, const cv::Vec3b& c) {
  for (auto it = region.begin<cv::Vec3b>(); it != region.end<cv::Vec3b>(); ++it) {
    if (*it == c) return true;
  }
  return false;
}

TEST(RenderErrorImage, ColoursErrorsUpToFullScaleAndDarkensUnscoredPixels) {
  constexpr double kFullScale_mm = 10.0;
  cv::Mat error(100, 120, CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  error.at<float>(10, 10) = 0.0f;
  error.at<float>(10, 20) = 4.0f;   // level 102
  error.at<float>(10, 30) = 10.0f;  // full scale
  error.at<float>(10, 40) = 25.0f;  // beyond: shown as full scale
  const cv::Mat image = RenderErrorImage(error, kFullScale_mm, "mm");
  ASSERT_EQ(image.type(), CV_8UC3);
  ASSERT_EQ(image.size(), cv::Size(120 + kErrorLegendWidth_px, 100));
  EXPECT_EQ(image.at<cv::Vec3b>(10, 10), Turbo(0));
  EXPECT_EQ(image.at<cv::Vec3b>(10, 20), Turbo(102));
  EXPECT_EQ(image.at<cv::Vec3b>(10, 30), Turbo(255));
  EXPECT_EQ(image.at<cv::Vec3b>(10, 40), Turbo(255));
  const cv::Vec3b dark = image.at<cv::Vec3b>(50, 50);
  EXPECT_LT(dark[0] + dark[1] + dark[2], 3 * 64);
  EXPECT_NE(dark, Turbo(0));
  // The legend holds the whole scale, and text.
  const cv::Mat legend = image(cv::Rect(120, 0, kErrorLegendWidth_px, 100));
  EXPECT_TRUE(Holds(legend, Turbo(0)));
  EXPECT_TRUE(Holds(legend, Turbo(255)));
  bool text = false;  // light grey: no colour of the map
  for (auto it = legend.begin<cv::Vec3b>(); it != legend.end<cv::Vec3b>(); ++it) {
    const cv::Vec3b c = *it;
    const int low = std::min({c[0], c[1], c[2]}), high = std::max({c[0], c[1], c[2]});
    text = text || (low > 150 && high - low < 10);
  }
  EXPECT_TRUE(text);
}

}  // namespace
}  // namespace hair4d
