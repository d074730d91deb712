#include "core/stereo/refinement.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <string>

#include "core/util/error.h"

namespace hair4d {
namespace {

constexpr double kMaxParabolaError_labels = 1e-3;
constexpr double kMaxStepError_labels = 0.5;
// Smoothing must bring the RMS label error below this share of the raw one.
constexpr double kMaxNoiseRatio = 0.6;
constexpr double kMaxDepthError_m = 1e-6;

// Quadratic cost s·(k − centre)² for each pixel; labels = nearest integer.
struct QuadraticProblem {
  CostVolume cost;
  cv::Mat labels;  // CV_32S
};

QuadraticProblem Quadratic(const cv::Mat& centre, int num_labels, float s) {
  QuadraticProblem q{CostVolume(centre.cols, centre.rows, num_labels),
                     cv::Mat(centre.rows, centre.cols, CV_32S)};
  for (int y = 0; y < centre.rows; ++y) {
    for (int x = 0; x < centre.cols; ++x) {
      const float c = centre.at<float>(y, x);
      for (int k = 0; k < num_labels; ++k) q.cost.at(k, y, x) = s * (k - c) * (k - c);
      q.labels.at<int>(y, x) = static_cast<int>(std::lround(c));
    }
  }
  return q;
}

std::string Message(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Refinement, ParabolaRecoversFractionalMinimum) {
  cv::Mat centre(6, 9, CV_32F);
  for (int y = 0; y < 6; ++y) {
    for (int x = 0; x < 9; ++x) centre.at<float>(y, x) = 10.0f + (x + 9 * y) / 54.0f - 0.45f;
  }
  const QuadraticProblem q = Quadratic(centre, 24, 0.05f);
  RefinementOptions options;
  options.smoothing_iterations = 0;
  const RefinedLabels r = RefineLabels(options, q.cost, q.labels, cv::Mat(), EdgeWeights());
  for (int y = 0; y < 6; ++y) {
    for (int x = 0; x < 9; ++x) {
      EXPECT_NEAR(r.labels.at<float>(y, x), centre.at<float>(y, x), kMaxParabolaError_labels);
      EXPECT_NEAR(r.curvature.at<float>(y, x), 0.1f, 1e-5);
    }
  }
}

TEST(Refinement, RangeEndsAndInvalidPixelsGetNoSubpixelOffset) {
  cv::Mat centre(1, 4, CV_32F);
  centre.at<float>(0, 0) = 0.2f;  // label 0, range end
  centre.at<float>(0, 1) = 4.8f;  // label 5, range end (6 labels)
  centre.at<float>(0, 2) = 2.3f;  // masked out
  centre.at<float>(0, 3) = 3.1f;  // kInvalidLabel
  const QuadraticProblem q = Quadratic(centre, 6, 0.1f);
  cv::Mat mask = cv::Mat::ones(1, 4, CV_8U);
  mask.at<uint8_t>(0, 2) = 0;
  cv::Mat labels = q.labels.clone();
  labels.at<int>(0, 3) = kInvalidLabel;
  const RefinedLabels r = RefineLabels(RefinementOptions(), q.cost, labels, mask, EdgeWeights());
  EXPECT_TRUE(std::isnan(r.labels.at<float>(0, 3)));
  EXPECT_FLOAT_EQ(r.labels.at<float>(0, 0), 0.0f);
  EXPECT_FLOAT_EQ(r.curvature.at<float>(0, 0), 0.0f);
  EXPECT_FLOAT_EQ(r.labels.at<float>(0, 1), 5.0f);
  EXPECT_TRUE(std::isnan(r.labels.at<float>(0, 2)));
}

TEST(Refinement, SmoothingReducesNoiseOnPlaneAndKeepsStep) {
  constexpr int kWidth = 40;
  constexpr int kHeight = 30;
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0.0f, 0.25f);
  cv::Mat truth(kHeight, kWidth, CV_32F);
  cv::Mat centre(kHeight, kWidth, CV_32F);
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      truth.at<float>(y, x) = (x < kWidth / 2 ? 10.0f : 30.0f) + 0.05f * x + 0.03f * y;
      centre.at<float>(y, x) = truth.at<float>(y, x) + noise(rng);
    }
  }
  const QuadraticProblem q = Quadratic(centre, 48, 0.05f);
  RefinementOptions raw_options;
  raw_options.smoothing_iterations = 0;
  RefinementOptions options;
  options.smoothing_iterations = 10;
  const RefinedLabels raw = RefineLabels(raw_options, q.cost, q.labels, cv::Mat(), EdgeWeights());
  const RefinedLabels smooth = RefineLabels(options, q.cost, q.labels, cv::Mat(), EdgeWeights());
  double raw_sq = 0.0, smooth_sq = 0.0;
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      const float t = truth.at<float>(y, x);
      raw_sq += std::pow(raw.labels.at<float>(y, x) - t, 2);
      smooth_sq += std::pow(smooth.labels.at<float>(y, x) - t, 2);
    }
    for (int x : {kWidth / 2 - 1, kWidth / 2}) {
      EXPECT_NEAR(smooth.labels.at<float>(y, x), truth.at<float>(y, x), kMaxStepError_labels)
          << "x " << x << " y " << y;
    }
  }
  EXPECT_LT(std::sqrt(smooth_sq), kMaxNoiseRatio * std::sqrt(raw_sq));
}

RefinedLabels Uniform(int width, int height, float label) {
  RefinedLabels r;
  r.labels = cv::Mat(height, width, CV_32F, cv::Scalar(label));
  r.curvature = cv::Mat(height, width, CV_32F, cv::Scalar(0.25f));
  r.cost = cv::Mat(height, width, CV_32F, cv::Scalar(0.1f));
  return r;
}

Camera TestCamera(int width, int height) {
  return LookAtCamera("ref", width, height, 50.0, Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 1),
                      Eigen::Vector3d(0, -1, 0));
}

TEST(Refinement, TinyComponentsRemoved) {
  RefinedLabels r = Uniform(40, 30, 10.0f);
  // A 3×3 island cut off by a ring of invalid pixels, and a 4×4 patch 15 labels
  // away inside the main region: both are components below 20 pixels.
  r.labels(cv::Rect(30, 2, 7, 7)).setTo(std::numeric_limits<float>::quiet_NaN());
  r.labels(cv::Rect(32, 4, 3, 3)).setTo(10.0f);
  r.labels(cv::Rect(10, 15, 4, 4)).setTo(25.0f);
  CleanupOptions options;
  options.min_component_pixels = 20;
  CleanupSummary summary;
  const DepthMap d =
      MakeDepthMap(options, r, DepthLabels{0.5, 1.5, 48}, TestCamera(40, 30), &summary);
  EXPECT_EQ(summary.dropped_component, 9 + 16);
  EXPECT_TRUE(std::isnan(d.depth_m.at<float>(5, 33)));
  EXPECT_TRUE(std::isnan(d.depth_m.at<float>(16, 11)));
  EXPECT_FALSE(std::isnan(d.depth_m.at<float>(25, 25)));
  EXPECT_EQ(summary.valid_pixels, 40 * 30 - 49 - 16);
}

TEST(Refinement, DropsHighCostAndFlatCurvatureAndConvertsDepth) {
  RefinedLabels r = Uniform(8, 8, 0.0f);
  for (int x = 0; x < 8; ++x) r.labels.col(x).setTo(static_cast<float>(x) * 6.5f);
  r.cost.at<float>(2, 2) = 0.95f;
  r.curvature.at<float>(3, 3) = 0.0f;
  const DepthLabels depth_labels{0.5, 1.5, 48};
  CleanupOptions options;
  options.min_component_pixels = 1;
  CleanupSummary summary;
  const DepthMap d = MakeDepthMap(options, r, depth_labels, TestCamera(8, 8), &summary);
  EXPECT_EQ(summary.dropped_cost, 1);
  EXPECT_EQ(summary.dropped_curvature, 1);
  EXPECT_TRUE(std::isnan(d.depth_m.at<float>(2, 2)));
  EXPECT_TRUE(std::isnan(d.depth_m.at<float>(3, 3)));
  EXPECT_EQ(d.confidence.at<float>(3, 3), 0.0f);
  EXPECT_NEAR(d.depth_m.at<float>(0, 0), 0.5, kMaxDepthError_m);
  EXPECT_NEAR(d.depth_m.at<float>(5, 3), depth_labels.Depth(19.5), kMaxDepthError_m);
  EXPECT_FLOAT_EQ(d.confidence.at<float>(5, 3), 0.5f);  // 0.25 / 0.5
}

TEST(Refinement, MarginIsRunnerUpCostBeyondExclusionAndDropsAmbiguousPixels) {
  // Quadratic cost around label 10 everywhere; pixel (1, 1) also has a second,
  // distant minimum at label 25 only 0.01 above its best.
  constexpr int kLabels = 32;
  constexpr float kCurvature = 0.02f;
  QuadraticProblem q = Quadratic(cv::Mat(4, 4, CV_32F, cv::Scalar(10.0f)), kLabels, kCurvature);
  q.cost.at(25, 1, 1) = 0.01f;
  RefinementOptions options;
  options.margin_exclusion_labels = 4;
  const RefinedLabels r = RefineLabels(options, q.cost, q.labels, cv::Mat(), EdgeWeights{});
  // Runner-up of a plain pixel: label 10 ± 5, cost 0.02 · 25 = 0.5.
  EXPECT_NEAR(r.margin.at<float>(0, 0), kCurvature * 25, 1e-6);
  EXPECT_NEAR(r.margin.at<float>(1, 1), 0.01, 1e-6);

  CleanupOptions cleanup;
  cleanup.min_component_pixels = 1;
  cleanup.min_margin = 0.1;
  CleanupSummary summary;
  const DepthMap d =
      MakeDepthMap(cleanup, r, DepthLabels{0.5, 1.5, kLabels}, TestCamera(4, 4), &summary);
  EXPECT_EQ(summary.dropped_margin, 1);
  EXPECT_TRUE(std::isnan(d.depth_m.at<float>(1, 1)));
  EXPECT_EQ(summary.valid_pixels, 15);
  // Without the threshold nothing is dropped for its margin.
  cleanup.min_margin.reset();
  MakeDepthMap(cleanup, r, DepthLabels{0.5, 1.5, kLabels}, TestCamera(4, 4), &summary);
  EXPECT_EQ(summary.dropped_margin, 0);
  EXPECT_EQ(summary.valid_pixels, 16);
}

TEST(Refinement, OptionsValidationNamesFieldValueAndRule) {
  RefinementOptions r;
  r.smoothing_iterations = -1;
  EXPECT_NE(Message([&] {
              r.Validate();
            }).find("RefinementOptions.smoothing_iterations: -1 must be >= 0"),
            std::string::npos);
  r = RefinementOptions();
  r.smoothing_weight = -0.5;
  EXPECT_NE(Message([&] { r.Validate(); }).find("RefinementOptions.smoothing_weight: -0.5"),
            std::string::npos);
  r = RefinementOptions();
  r.max_label_jump = -2;
  EXPECT_NE(Message([&] { r.Validate(); }).find("RefinementOptions.max_label_jump: -2"),
            std::string::npos);
  r = RefinementOptions();
  r.margin_exclusion_labels = 0;
  EXPECT_NE(Message([&] {
              r.Validate();
            }).find("RefinementOptions.margin_exclusion_labels: 0 must be >= 1"),
            std::string::npos);
  CleanupOptions c;
  c.max_cost = 0.0;
  EXPECT_NE(Message([&] { c.Validate(); }).find("CleanupOptions.max_cost: 0"), std::string::npos);
  c = CleanupOptions();
  c.min_curvature = -1.0;
  EXPECT_NE(Message([&] { c.Validate(); }).find("CleanupOptions.min_curvature: -1"),
            std::string::npos);
  c = CleanupOptions();
  c.min_margin = std::numeric_limits<double>::infinity();
  EXPECT_NE(Message([&] { c.Validate(); }).find("CleanupOptions.min_margin: inf must be finite"),
            std::string::npos);
  c = CleanupOptions();
  c.full_confidence_curvature = 0.0;
  EXPECT_NE(Message([&] { c.Validate(); }).find("CleanupOptions.full_confidence_curvature: 0"),
            std::string::npos);
  c = CleanupOptions();
  c.min_component_pixels = 0;
  EXPECT_NE(
      Message([&] { c.Validate(); }).find("CleanupOptions.min_component_pixels: 0 must be >= 1"),
      std::string::npos);
  c = CleanupOptions();
  c.component_max_label_jump = 0.0;
  EXPECT_NE(Message([&] { c.Validate(); }).find("CleanupOptions.component_max_label_jump: 0"),
            std::string::npos);
}

TEST(Refinement, MismatchedInputsAreRejected) {
  const CostVolume cost(8, 6, 4);
  EXPECT_NE(Message([&] {
              RefineLabels(RefinementOptions(), cost, cv::Mat::zeros(5, 8, CV_32S), cv::Mat(),
                           EdgeWeights());
            }).find("labels: size 8x5"),
            std::string::npos);
  EXPECT_NE(Message([&] {
              RefineLabels(RefinementOptions(), cost, cv::Mat(6, 8, CV_32S, cv::Scalar(9)),
                           cv::Mat(), EdgeWeights());
            }).find("labels: label 9 at pixel (0, 0) is outside [0, 4)"),
            std::string::npos);
  EXPECT_NE(Message([&] {
              MakeDepthMap(CleanupOptions(), Uniform(8, 6, 1.0f), DepthLabels(), TestCamera(9, 6));
            }).find("camera ref: size 9x6"),
            std::string::npos);
}

}  // namespace
}  // namespace hair4d
