#include "core/orientation/orientation_preview.h"

#include <gtest/gtest.h>

#include <cmath>

namespace hair4d {
namespace {

OrientationField UniformField(double theta_rad, double confidence) {
  OrientationField field;
  field.re = cv::Mat(4, 5, CV_32F, cv::Scalar(confidence * std::cos(2 * theta_rad)));
  field.im = cv::Mat(4, 5, CV_32F, cv::Scalar(confidence * std::sin(2 * theta_rad)));
  field.confidence = cv::Mat(4, 5, CV_32F, cv::Scalar(confidence));
  field.theta = cv::Mat(4, 5, CV_32F, cv::Scalar(theta_rad));
  field.mask = cv::Mat(4, 5, CV_8U, cv::Scalar(255));
  return field;
}

TEST(OrientationPreview, HueFollowsOrientationAndBrightnessConfidence) {
  const cv::Mat horizontal = OrientationPreview(UniformField(0.0, 1.0));
  ASSERT_EQ(horizontal.type(), CV_8UC3);
  ASSERT_EQ(horizontal.size(), cv::Size(5, 4));
  // θ = 0: red (BGR).
  EXPECT_EQ(horizontal.at<cv::Vec3b>(0, 0), cv::Vec3b(0, 0, 255));
  // θ = π/2: hue 90 (cyan).
  const cv::Mat vertical = OrientationPreview(UniformField(M_PI / 2, 1.0));
  EXPECT_EQ(vertical.at<cv::Vec3b>(1, 1), cv::Vec3b(255, 255, 0));
  // θ just below π looks like θ = 0.
  const cv::Mat almost_pi = OrientationPreview(UniformField(M_PI - 1e-4, 1.0));
  EXPECT_EQ(almost_pi.at<cv::Vec3b>(2, 2), cv::Vec3b(0, 0, 255));
  // Half confidence: half brightness; zero confidence (outside the mask): black.
  const cv::Mat dim = OrientationPreview(UniformField(0.0, 0.5));
  EXPECT_NEAR(dim.at<cv::Vec3b>(0, 0)[2], 128, 1);
  const cv::Mat black = OrientationPreview(UniformField(0.3, 0.0));
  EXPECT_EQ(black.at<cv::Vec3b>(3, 4), cv::Vec3b(0, 0, 0));
}

}  // namespace
}  // namespace hair4d
