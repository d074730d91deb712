#include "temporal/depth_warp.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "core/util/error.h"

namespace hair4d {
namespace {

constexpr int kW = 96, kH = 72;
constexpr int kShiftX = 3, kShiftY = 2;  // image motion from t−1 to t, pixels
constexpr float kMaxDepthError_m = 2e-3f;
constexpr double kMinShareFollowed = 0.9;

// Smooth random texture (the flow needs structure everywhere).
cv::Mat Texture() {
  cv::Mat noise(kH + 20, kW + 20, CV_32F);
  cv::RNG rng(9);
  rng.fill(noise, cv::RNG::UNIFORM, 0.0, 1.0);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 2.0);
  cv::normalize(noise, noise, 0, 255, cv::NORM_MINMAX);
  cv::Mat grey;
  noise.convertTo(grey, CV_8U);
  return grey;
}

// Depth that varies along x: 0.6 m + 1 mm per column.
float DepthAt(float x) { return 0.6f + 1e-3f * x; }

// Two frames of the texture moving by (kShiftX, kShiftY), and frame t−1's depth (DepthAt).
struct MovingScene {
  cv::Mat previous, current, depth;
};

MovingScene MakeMovingScene() {
  const cv::Mat texture = Texture();
  MovingScene scene;
  scene.previous = texture(cv::Rect(10, 10, kW, kH)).clone();
  scene.current = texture(cv::Rect(10 - kShiftX, 10 - kShiftY, kW, kH)).clone();
  scene.depth = cv::Mat(kH, kW, CV_32F);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) scene.depth.at<float>(y, x) = DepthAt(static_cast<float>(x));
  }
  return scene;
}

TEST(WarpDepthPrediction, FollowsTheImageMotion) {
  const MovingScene scene = MakeMovingScene();
  const cv::Mat &previous = scene.previous, &current = scene.current, &depth = scene.depth;
  const DepthPrediction p = WarpDepthPrediction(depth, previous, current, DepthWarpOptions{});
  // Content at p in t was at p − shift in t−1.
  int followed = 0, total = 0;
  for (int y = 10; y < kH - 10; ++y) {
    for (int x = 10; x < kW - 10; ++x) {
      ++total;
      const float z = p.depth_m.at<float>(y, x);
      if (std::abs(z - DepthAt(static_cast<float>(x - kShiftX))) < kMaxDepthError_m) ++followed;
      EXPECT_LE(p.near_m.at<float>(y, x), z);
      EXPECT_GE(p.far_m.at<float>(y, x), z);
    }
  }
  EXPECT_GE(static_cast<double>(followed) / total, kMinShareFollowed);

  DepthWarpOptions no_flow;
  no_flow.use_flow = false;
  const DepthPrediction same = WarpDepthPrediction(depth, previous, current, no_flow);
  EXPECT_FLOAT_EQ(same.depth_m.at<float>(30, 40), DepthAt(40));
}

TEST(WarpDepthPrediction, FlowAtAPyramidLevelFollowsTheFullResolutionMotion) {
  const MovingScene scene = MakeMovingScene();
  const cv::Mat &previous = scene.previous, &current = scene.current, &depth = scene.depth;
  DepthWarpOptions options;
  options.flow_level = 1;
  const DepthPrediction p = WarpDepthPrediction(depth, previous, current, options);
  // The column each prediction came from gives the motion the flow found, in
  // full-resolution pixels (vectors left at half scale would give 1.5 px).
  std::vector<float> shifts;
  for (int y = 12; y < kH - 12; ++y) {
    for (int x = 12; x < kW - 12; ++x) {
      shifts.push_back(x - (p.depth_m.at<float>(y, x) - DepthAt(0)) / 1e-3f);
    }
  }
  std::nth_element(shifts.begin(), shifts.begin() + shifts.size() / 2, shifts.end());
  EXPECT_NEAR(shifts[shifts.size() / 2], kShiftX, 0.5);
  options.flow_level = 4;
  EXPECT_THROW(options.Validate(), OptionsError);
}

TEST(WarpDepthPrediction, FillsSmallHolesAndLeavesLargeOnesInvalid) {
  const cv::Mat image = Texture()(cv::Rect(0, 0, kW, kH)).clone();
  cv::Mat depth(kH, kW, CV_32F, cv::Scalar(0.7f));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  depth(cv::Rect(10, 10, 4, 4)).setTo(nan);    // small hole: filled
  depth(cv::Rect(40, 20, 40, 40)).setTo(nan);  // large hole: its centre stays invalid
  depth.at<float>(9, 9) = 0.69f;               // widens the filled pixels' interval
  DepthWarpOptions options;
  options.use_flow = false;
  options.fill_iterations = 4;
  const DepthPrediction p = WarpDepthPrediction(depth, image, image, options);
  EXPECT_TRUE(std::isfinite(p.depth_m.at<float>(11, 11)));
  EXPECT_FLOAT_EQ(p.near_m.at<float>(10, 10), 0.69f);
  EXPECT_TRUE(std::isfinite(p.depth_m.at<float>(20, 43)));  // within 4 rings of the edge
  EXPECT_TRUE(std::isnan(p.depth_m.at<float>(40, 60)));
  options.fill_iterations = 0;
  EXPECT_TRUE(
      std::isnan(WarpDepthPrediction(depth, image, image, options).depth_m.at<float>(11, 11)));
}

TEST(WarpDepthPrediction, RejectsMismatchedInputsAndBadOptions) {
  const cv::Mat image(kH, kW, CV_8U, cv::Scalar(0));
  EXPECT_THROW(WarpDepthPrediction(cv::Mat(kH, kW + 1, CV_32F), image, image, DepthWarpOptions{}),
               MismatchError);
  DepthWarpOptions bad;
  bad.flow_levels = 0;
  try {
    bad.Validate();
    FAIL() << "no error";
  } catch (const OptionsError &e) {
    EXPECT_NE(std::string(e.what()).find("DepthWarpOptions.flow_levels"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace hair4d
