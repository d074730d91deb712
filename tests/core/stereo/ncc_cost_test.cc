#include "core/stereo/ncc_cost.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "core/util/error.h"
#include "tests/core/stereo/plane_scene.h"

namespace hair4d {
namespace {

using testing::NoiseTexture;
using testing::PlaneRig;
using testing::RenderPlane;
using testing::ShareAtLabel;

constexpr int kWidth = 200;
constexpr int kHeight = 150;
constexpr double kFocal_px = 320;
constexpr double kBaseline_m = 0.15;
constexpr int kTrueLabel = 18;
constexpr int kLabelTolerance = 1;
// Share of reference pixels whose NCC minimum is at the true label ±1.
constexpr double kMinShare = 0.9;

struct Scene {
  std::vector<Camera> cameras;
  std::vector<cv::Mat> images;
  DepthLabels labels;
  double depth_m = 0;
};

Scene MakeScene() {
  Scene scene;
  scene.labels.depth_min_m = 0.45;
  scene.labels.depth_max_m = 0.8;
  scene.labels.count = 40;
  scene.depth_m = scene.labels.Depth(kTrueLabel);
  scene.cameras = PlaneRig(kWidth, kHeight, kFocal_px, scene.depth_m, kBaseline_m);
  const cv::Mat texture = NoiseTexture(5);
  for (const Camera& camera : scene.cameras) {
    scene.images.push_back(RenderPlane(camera, texture, scene.depth_m));
  }
  return scene;
}

TEST(NccCost, MinimumAtTrueDepthOnRandomTexturePlane) {
  const Scene scene = MakeScene();
  const MatchingCost cost = ComputeNccCost(scene.cameras, scene.images, {}, 0, scene.labels, {});
  ASSERT_EQ(cost.volume.num_labels(), scene.labels.count);
  const double share = ShareAtLabel(cost.volume, cost.valid, kTrueLabel, kLabelTolerance);
  std::cout << "NCC share at true label +-1: " << share << "\n";
  EXPECT_GT(share, kMinShare);
  for (size_t i = 0; i < cost.volume.slice_size() * cost.volume.num_labels(); ++i) {
    ASSERT_GE(cost.volume.data()[i], 0.0f);
    ASSERT_LE(cost.volume.data()[i], 1.0f);
  }
}

TEST(NccCost, AcceptsEightBitColourImagesAndMasks) {
  Scene scene = MakeScene();
  std::vector<cv::Mat> colour, masks;
  for (const cv::Mat& grey : scene.images) {
    cv::Mat bytes, bgr;
    grey.convertTo(bytes, CV_8U, 255.0);
    cv::cvtColor(bytes, bgr, cv::COLOR_GRAY2BGR);
    colour.push_back(bgr);
    masks.push_back(cv::Mat(kHeight, kWidth, CV_8U, cv::Scalar(255)));
  }
  masks[0](cv::Rect(0, 0, 40, kHeight)).setTo(0);
  const MatchingCost cost = ComputeNccCost(scene.cameras, colour, masks, 0, scene.labels, {});
  EXPECT_EQ(cv::countNonZero(cost.valid), (kWidth - 40) * kHeight);
  EXPECT_EQ(cost.volume.at(3, 10, 10), 0.0f);  // outside the reference mask
  EXPECT_GT(ShareAtLabel(cost.volume, cost.valid, kTrueLabel, kLabelTolerance), kMinShare);
}

TEST(NccCost, FlatImagesCostOne) {
  Scene scene = MakeScene();
  for (cv::Mat& image : scene.images) image.setTo(0.5);
  const MatchingCost cost = ComputeNccCost(scene.cameras, scene.images, {}, 0, scene.labels, {});
  EXPECT_FLOAT_EQ(cost.volume.at(10, kHeight / 2, kWidth / 2), 1.0f);
}

// Largest |a − b| over the entries of two volumes where `take(k, y, x)` holds.
template <typename Take>
float MaxDifference(const CostVolume& a, const CostVolume& b, Take take) {
  float worst = 0.0f;
  for (int k = 0; k < a.num_labels(); ++k) {
    for (int y = 0; y < a.height(); ++y) {
      for (int x = 0; x < a.width(); ++x) {
        if (take(k, y, x)) worst = std::max(worst, std::abs(a.at(k, y, x) - b.at(k, y, x)));
      }
    }
  }
  return worst;
}

// Box filters run on a box per label instead of the whole image: summation order
// may differ in the last bits.
constexpr float kSameCost = 1e-5f;

TEST(NccCost, MaskedReferenceMatchesTheWholeImagesCostInsideTheMask) {
  const Scene scene = MakeScene();
  const MatchingCost whole = ComputeNccCost(scene.cameras, scene.images, {}, 0, scene.labels, {});
  std::vector<cv::Mat> masks(scene.cameras.size(),
                             cv::Mat(kHeight, kWidth, CV_8U, cv::Scalar(255)));
  masks[0] = cv::Mat(kHeight, kWidth, CV_8U, cv::Scalar(0));
  masks[0](cv::Rect(70, 40, 50, 60)).setTo(255);
  const MatchingCost part = ComputeNccCost(scene.cameras, scene.images, masks, 0, scene.labels, {});
  EXPECT_LE(MaxDifference(whole.volume, part.volume,
                          [&](int, int y, int x) { return part.valid.at<uchar>(y, x) != 0; }),
            kSameCost);
  EXPECT_EQ(part.volume.at(kTrueLabel, 10, 10), 0.0f);  // outside the reference mask
}

TEST(NccCost, BandComputesItsLabelsAsTheFullRangeDoesAndChargesOneElsewhere) {
  const Scene scene = MakeScene();
  const MatchingCost full = ComputeNccCost(scene.cameras, scene.images, {}, 0, scene.labels, {});
  // Left half: a band around the truth; right half: a band far from it.
  LabelBand band;
  band.lo = cv::Mat(kHeight, kWidth, CV_32S, cv::Scalar(kTrueLabel - 3));
  band.hi = cv::Mat(kHeight, kWidth, CV_32S, cv::Scalar(kTrueLabel + 3));
  band.lo(cv::Rect(kWidth / 2, 0, kWidth / 2, kHeight)).setTo(30);
  band.hi(cv::Rect(kWidth / 2, 0, kWidth / 2, kHeight)).setTo(36);
  const MatchingCost banded =
      ComputeNccCost(scene.cameras, scene.images, {}, 0, scene.labels, {}, band);
  auto in_band = [&](int k, int y, int x) {
    return k >= band.lo.at<int>(y, x) && k <= band.hi.at<int>(y, x);
  };
  EXPECT_LE(MaxDifference(full.volume, banded.volume, in_band), kSameCost);
  int outside = 0, charged = 0;
  for (int k = 0; k < scene.labels.count; ++k) {
    for (int y = 0; y < kHeight; y += 7) {
      for (int x = 0; x < kWidth; x += 7) {
        if (in_band(k, y, x)) continue;
        ++outside;
        charged += banded.volume.at(k, y, x) == 1.0f;
      }
    }
  }
  EXPECT_GT(outside, 0);
  EXPECT_EQ(charged, outside);
  // The band around the truth still finds it.
  cv::Mat left = banded.valid.clone();
  left(cv::Rect(kWidth / 2, 0, kWidth / 2, kHeight)).setTo(0);
  EXPECT_GT(ShareAtLabel(banded.volume, left, kTrueLabel, kLabelTolerance), kMinShare);
}

TEST(NccCost, RejectsMismatchedInputs) {
  const Scene scene = MakeScene();
  std::vector<cv::Mat> three(scene.images.begin(), scene.images.begin() + 3);
  EXPECT_THROW(ComputeNccCost(scene.cameras, three, {}, 0, scene.labels, {}), MismatchError);
  std::vector<cv::Mat> bad_masks(4, cv::Mat(10, 10, CV_8U, cv::Scalar(1)));
  try {
    ComputeNccCost(scene.cameras, scene.images, bad_masks, 0, scene.labels, {});
    FAIL();
  } catch (const MismatchError& e) {
    EXPECT_NE(std::string(e.what()).find("NCC mask 0"), std::string::npos) << e.what();
  }
}

TEST(NccCostOptions, ValidateNamesFieldValueAndRule) {
  NccCostOptions o;
  EXPECT_NO_THROW(o.Validate());
  auto expect = [](const NccCostOptions& options, const std::string& field,
                   const std::string& value) {
    try {
      options.Validate();
      FAIL() << field;
    } catch (const OptionsError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(value), std::string::npos) << e.what();
    }
  };
  o.window_radius_px = 0;
  expect(o, "window_radius_px", "0");
  o = {};
  o.min_variance = -1;
  expect(o, "min_variance", "-1");
  o = {};
  o.views_kept = 17;
  expect(o, "views_kept", "17");
  o = {};
  o.num_threads = 0;
  expect(o, "num_threads", "0");
}

}  // namespace
}  // namespace hair4d
