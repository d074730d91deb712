// The blended data term of the per-frame stereo (DataTerm::kBlend): BlendCosts,
// and FrameStereo wiring it between the orientation and colour NCC costs.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "core/stereo/frame_stereo.h"
#include "core/util/error.h"
#include "tests/core/stereo/plane_scene.h"

namespace hair4d {
namespace {

constexpr int kWidth = 120;
constexpr int kHeight = 90;
constexpr double kFocal_px = 200;
constexpr double kBaseline_m = 0.15;
constexpr double kDepth_m = 0.6;

TEST(BlendCosts, IsTheWeightedSumEntryByEntry) {
  CostVolume orientation(3, 2, 4), ncc(3, 2, 4);
  for (int k = 0; k < 4; ++k) {
    for (int y = 0; y < 2; ++y) {
      for (int x = 0; x < 3; ++x) {
        orientation.at(k, y, x) = 0.1f * (k + 1);
        ncc.at(k, y, x) = 0.05f * (x + y + 1);
      }
    }
  }
  const CostVolume before = orientation;
  BlendCosts(ncc, 0.25f, &orientation);
  for (int k = 0; k < 4; ++k) {
    for (int y = 0; y < 2; ++y) {
      for (int x = 0; x < 3; ++x) {
        EXPECT_FLOAT_EQ(orientation.at(k, y, x),
                        0.75f * before.at(k, y, x) + 0.25f * ncc.at(k, y, x));
      }
    }
  }
  CostVolume other(3, 2, 5);
  EXPECT_THROW(BlendCosts(other, 0.5f, &orientation), MismatchError);
}

using Scene = testing::PlaneFrame;

Scene PlaneScene() {
  return testing::RenderPlaneFrame(kWidth, kHeight, kFocal_px, kDepth_m, kBaseline_m, 11);
}

DepthMap Solve(const Scene& scene, DataTerm term, double ncc_weight) {
  FrameStereoOptions options;
  options.depth_range = DepthRange{0.45, 0.8};
  options.filter_bank.num_orientations = 36;
  options.data_term = term;
  options.ncc_weight = ncc_weight;
  FrameStereo stereo(scene.rig, options);
  stereo.SetFrame(scene.images, scene.masks);
  FrameStereoSummary summary;
  return stereo.Reconstruct(0, &summary);
}

// Pixels valid in either map whose depths differ (or whose validity does).
int Differing(const cv::Mat& a, const cv::Mat& b) {
  int differing = 0;
  for (int y = 0; y < a.rows; ++y) {
    for (int x = 0; x < a.cols; ++x) {
      const float da = a.at<float>(y, x), db = b.at<float>(y, x);
      if (!std::isfinite(da) && !std::isfinite(db)) continue;
      if (std::isfinite(da) != std::isfinite(db) || std::abs(da - db) > 1e-6f) ++differing;
    }
  }
  return differing;
}

TEST(FrameStereoBlend, WeightZeroIsTheOrientationTermAndWeightOneTheNccTerm) {
  const Scene scene = PlaneScene();
  const DepthMap orientation = Solve(scene, DataTerm::kOrientation, 0.5);
  const DepthMap ncc = Solve(scene, DataTerm::kColorNcc, 0.5);
  ASSERT_GT(cv::countNonZero(orientation.depth_m == orientation.depth_m), kWidth * kHeight / 2);
  // The two terms differ on this scene, so the checks below can tell them apart.
  ASSERT_GT(Differing(orientation.depth_m, ncc.depth_m), 0);
  EXPECT_EQ(Differing(Solve(scene, DataTerm::kBlend, 0.0).depth_m, orientation.depth_m), 0);
  EXPECT_EQ(Differing(Solve(scene, DataTerm::kBlend, 1.0).depth_m, ncc.depth_m), 0);
  // In between, most pixels land at the plane's depth.
  const DepthMap blend = Solve(scene, DataTerm::kBlend, 0.8);
  int valid = 0, at_plane = 0;
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      const float z = blend.depth_m.at<float>(y, x);
      if (!std::isfinite(z)) continue;
      ++valid;
      at_plane += std::abs(z - kDepth_m) < 0.005;
    }
  }
  EXPECT_GT(valid, kWidth * kHeight / 2);
  EXPECT_GT(static_cast<double>(at_plane) / valid, 0.9);
}

TEST(FrameStereoBlend, WeightOutsideTheUnitIntervalIsNamed) {
  FrameStereoOptions options;
  options.ncc_weight = 1.5;
  try {
    options.Validate();
    FAIL() << "ncc_weight 1.5 accepted";
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find("ncc_weight"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hair4d
