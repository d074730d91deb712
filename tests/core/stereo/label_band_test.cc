// Label bands (core/stereo/label_band.h) and the band-aware stages: the band
// computed from a prediction, and the orientation cost, the aggregation and the
// MRF restricted to it giving the full computation's values inside it.
#include "core/stereo/label_band.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/orientation/filter_bank.h"
#include "core/orientation/orientation_field.h"
#include "core/stereo/aggregation.h"
#include "core/stereo/mrf.h"
#include "core/stereo/orientation_cost.h"
#include "core/util/error.h"
#include "tests/core/stereo/plane_scene.h"

namespace hair4d {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
// Float tolerance of "the same value" (the banded filter runs the same operations on a
// sub-rectangle; box sums of a region may round differently from the whole slice).
constexpr float kSameCost = 1e-5f;

DepthLabels Labels() {
  DepthLabels labels;
  labels.depth_min_m = 0.5;
  labels.depth_max_m = 1.0;
  labels.count = 64;
  return labels;
}

DepthPrediction ConstantPrediction(int width, int height, float depth_m) {
  DepthPrediction p;
  p.depth_m = cv::Mat(height, width, CV_32F, cv::Scalar(depth_m));
  p.near_m = p.depth_m.clone();
  p.far_m = p.depth_m.clone();
  return p;
}

TEST(PredictLabels, BandCoversTheFastestMotionPlusTheMargin) {
  const DepthLabels labels = Labels();
  const cv::Mat mask(4, 5, CV_8U, cv::Scalar(255));
  DepthPrediction prediction = ConstantPrediction(5, 4, 0.7f);
  prediction.near_m.at<float>(1, 1) = 0.69f;
  prediction.far_m.at<float>(1, 1) = 0.72f;
  LabelPropagationOptions options;
  options.max_speed_m_per_s = 1.0;  // 10 mm at 100 fps
  options.margin_labels = 2;
  const PredictedLabels p = PredictLabels(prediction, labels, mask, 100.0, options);
  EXPECT_EQ(p.predicted_pixels, 20);
  const int lo = static_cast<int>(std::floor(labels.Label(0.69))) - 2;
  const int hi = static_cast<int>(std::ceil(labels.Label(0.71))) + 2;
  EXPECT_EQ(p.band.lo.at<int>(0, 0), lo);
  EXPECT_EQ(p.band.hi.at<int>(0, 0), hi);
  EXPECT_NEAR(p.label.at<float>(0, 0), labels.Label(0.7), 1e-4);
  // The wider interval of pixel (1, 1) widens its band.
  EXPECT_EQ(p.band.lo.at<int>(1, 1), static_cast<int>(std::floor(labels.Label(0.68))) - 2);
  EXPECT_EQ(p.band.hi.at<int>(1, 1), static_cast<int>(std::ceil(labels.Label(0.73))) + 2);
  EXPECT_LT(p.mean_band_labels, labels.count / 3.0);
}

TEST(PredictLabels, PixelsWithoutAPredictionGetTheFullRange) {
  const DepthLabels labels = Labels();
  cv::Mat mask(2, 3, CV_8U, cv::Scalar(255));
  DepthPrediction prediction = ConstantPrediction(3, 2, 0.7f);
  prediction.depth_m.at<float>(0, 0) = kNaN;  // hole
  prediction.depth_m.at<float>(0, 1) = 3.0f;  // beyond the label range: no prediction
  prediction.near_m.at<float>(0, 1) = 3.0f;
  prediction.far_m.at<float>(0, 1) = 3.0f;
  mask.at<uchar>(1, 2) = 0;  // not in the stereo
  const PredictedLabels p =
      PredictLabels(prediction, labels, mask, 100.0, LabelPropagationOptions{});
  EXPECT_EQ(p.predicted_pixels, 3);
  for (int x : {0, 1}) {
    EXPECT_EQ(p.band.lo.at<int>(0, x), 0);
    EXPECT_EQ(p.band.hi.at<int>(0, x), labels.count - 1);
    EXPECT_TRUE(std::isnan(p.label.at<float>(0, x)));
  }
  EXPECT_TRUE(std::isnan(p.label.at<float>(1, 2)));
  EXPECT_GT(p.band.lo.at<int>(0, 2), 0);
}

TEST(PredictLabels, RejectsMismatchedMapsAndBadOptions) {
  const cv::Mat mask(2, 3, CV_8U, cv::Scalar(255));
  EXPECT_THROW(PredictLabels(ConstantPrediction(4, 2, 0.7f), Labels(), mask, 100.0,
                             LabelPropagationOptions{}),
               MismatchError);
  LabelPropagationOptions bad;
  bad.max_speed_m_per_s = 0;
  try {
    bad.Validate();
    FAIL() << "no error";
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find("LabelPropagationOptions.max_speed_m_per_s"),
              std::string::npos)
        << e.what();
  }
  bad = LabelPropagationOptions{};
  bad.temporal_truncation_labels = 0;
  EXPECT_THROW(bad.Validate(), OptionsError);
}

TEST(WidenBand, AddsLabelsOnEachSideWithinTheRange) {
  LabelBand band;
  band.lo = (cv::Mat_<int>(1, 2) << 0, 10);
  band.hi = (cv::Mat_<int>(1, 2) << 5, 19);
  const LabelBand wide = WidenBand(band, 2, 20);
  EXPECT_EQ(wide.lo.at<int>(0, 0), 0);
  EXPECT_EQ(wide.lo.at<int>(0, 1), 8);
  EXPECT_EQ(wide.hi.at<int>(0, 0), 7);
  EXPECT_EQ(wide.hi.at<int>(0, 1), 19);
}

// A band that differs between image regions: left third [5, 14], middle [20, 35],
// right the full range.
LabelBand RegionBand(int width, int height, int num_labels) {
  LabelBand band;
  band.lo = cv::Mat(height, width, CV_32S, cv::Scalar(0));
  band.hi = cv::Mat(height, width, CV_32S, cv::Scalar(num_labels - 1));
  band.lo(cv::Rect(0, 0, width / 3, height)).setTo(5);
  band.hi(cv::Rect(0, 0, width / 3, height)).setTo(14);
  band.lo(cv::Rect(width / 3, 0, width / 3, height)).setTo(20);
  band.hi(cv::Rect(width / 3, 0, width / 3, height)).setTo(35);
  return band;
}

bool InBand(const LabelBand& band, int k, int y, int x) {
  return k >= band.lo.at<int>(y, x) && k <= band.hi.at<int>(y, x);
}

TEST(BandedAggregation, EqualsTheWholeSliceFilterInsideTheBand) {
  constexpr int kW = 90, kH = 70, kLabels = 40;
  cv::RNG rng(7);
  CostVolume cost(kW, kH, kLabels);
  for (size_t i = 0; i < cost.slice_size() * kLabels; ++i) cost.data()[i] = rng.uniform(0.0f, 1.0f);
  cv::Mat re(kH, kW, CV_32F), im(kH, kW, CV_32F), mask(kH, kW, CV_8U);
  rng.fill(re, cv::RNG::UNIFORM, -1.0, 1.0);
  rng.fill(im, cv::RNG::UNIFORM, -1.0, 1.0);
  rng.fill(mask, cv::RNG::UNIFORM, 0, 4);
  mask = mask > 0;
  const LabelBand band = RegionBand(kW, kH, kLabels);
  for (AggregationMethod method : {AggregationMethod::kGuided, AggregationMethod::kBox}) {
    AggregationOptions options;
    options.method = method;
    options.radius_px = 3;
    CostVolume full = cost, banded = cost;
    AggregateCost(re, im, mask, options, &full);
    AggregateCost(re, im, mask, options, &banded, band);
    int compared = 0, untouched = 0;
    for (int k = 0; k < kLabels; ++k) {
      for (int y = 0; y < kH; ++y) {
        for (int x = 0; x < kW; ++x) {
          if (!mask.at<uchar>(y, x)) continue;
          if (InBand(band, k, y, x)) {
            ASSERT_NEAR(banded.at(k, y, x), full.at(k, y, x), kSameCost)
                << k << " " << x << " " << y;
            ++compared;
          } else if (banded.at(k, y, x) == cost.at(k, y, x)) {
            ++untouched;
          }
        }
      }
    }
    EXPECT_GT(compared, 0);
    // Less work: most out-of-band entries were never filtered.
    EXPECT_GT(untouched, compared / 4);
  }
}

TEST(BandedOrientationCost, EqualsTheFullVolumeInsideTheBandAndTdOutside) {
  constexpr int kW = 120, kH = 90;
  DepthLabels labels;
  labels.depth_min_m = 0.45;
  labels.depth_max_m = 0.8;
  labels.count = 40;
  const double depth_m = labels.Depth(18);
  const std::vector<Camera> cameras = testing::PlaneRig(kW, kH, 200, depth_m, 0.15);
  const FilterBank bank{FilterBankOptions{}};
  const cv::Mat texture = testing::StrandTexture(5);
  std::vector<OrientationPyramid> pyramids;
  for (const Camera& camera : cameras) {
    pyramids.push_back(ComputeOrientationPyramid(testing::RenderPlane(camera, texture, depth_m),
                                                 cv::Mat(), bank, OrientationFieldOptions{}));
  }
  const OrientationCostOptions options;
  const LabelBand band = RegionBand(kW, kH, labels.count);
  const MatchingCost full = ComputeOrientationCost(cameras, pyramids, 0, labels, options);
  const MatchingCost banded = ComputeOrientationCost(cameras, pyramids, 0, labels, options, band);
  for (int k = 0; k < labels.count; ++k) {
    for (int y = 0; y < kH; ++y) {
      for (int x = 0; x < kW; ++x) {
        if (!full.valid.at<uchar>(y, x)) continue;
        const float expected = InBand(band, k, y, x) ? full.volume.at(k, y, x)
                                                     : static_cast<float>(options.truncation);
        ASSERT_EQ(banded.volume.at(k, y, x), expected) << k << " " << x << " " << y;
      }
    }
  }
}

TEST(BandedMrf, MovesVisitOnlyTheBandAndMatchTheFullSolveWhenTheBandHoldsTheOptimum) {
  // A noisy two-level step: labels 8 (left) and 26 (right) of 40.
  constexpr int kW = 40, kH = 30, kLabels = 40;
  cv::RNG rng(3);
  CostVolume cost(kW, kH, kLabels);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      const int truth = x < kW / 2 ? 8 : 26;
      for (int k = 0; k < kLabels; ++k) {
        cost.at(k, y, x) = std::min(1.0f, 0.08f * std::abs(k - truth)) + rng.uniform(0.0f, 0.3f);
      }
    }
  }
  MrfOptions options;
  options.lambda = 0.2;
  options.label_skip_margin.reset();  // exact moves
  MrfTerms terms;
  const MrfResult full = SolveMrf(options, cost, terms);
  terms.band.lo = cv::Mat(kH, kW, CV_32S, cv::Scalar(3));
  terms.band.hi = cv::Mat(kH, kW, CV_32S, cv::Scalar(13));
  terms.band.lo(cv::Rect(kW / 2, 0, kW / 2, kH)).setTo(20);
  terms.band.hi(cv::Rect(kW / 2, 0, kW / 2, kH)).setTo(31);
  const MrfResult banded = SolveMrf(options, cost, terms);
  EXPECT_EQ(cv::countNonZero(full.labels != banded.labels), 0);
  EXPECT_LT(banded.summary.moves_solved, full.summary.moves_solved);
  EXPECT_NEAR(banded.summary.final_energy, full.summary.final_energy,
              1e-6 * full.summary.final_energy);
}

}  // namespace
}  // namespace hair4d
