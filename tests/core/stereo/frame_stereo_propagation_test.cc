// Label propagation in the per-frame stereo (FrameStereo::Reconstruct with a
// depth prediction, ALGORITHM.md §8.1) on a small textured plane scene.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "core/stereo/depth_ordering.h"
#include "core/stereo/frame_stereo.h"
#include "core/stereo/view_support.h"
#include "tests/core/stereo/plane_scene.h"

namespace hair4d {
namespace {

constexpr int kWidth = 120;
constexpr int kHeight = 90;
constexpr double kFocal_px = 200;
constexpr double kBaseline_m = 0.15;
constexpr double kDepthMin_m = 0.45;
constexpr double kDepthMax_m = 0.8;
constexpr double kDepth_m = 0.6;
// Share of valid pixels whose depth must equal the full solve's.
constexpr double kMinShareSame = 0.99;
// Labels around the truth that the band surely holds (Δz = 10 mm is ~1 label here, + 2).
constexpr double kInBandLabels = 2.0;
// Depth of a label step near kDepth_m is ~12 mm; "at a label" means within a third of it.
constexpr double kLabelFraction = 0.33;
// The V-shaped temporal term moves the refined (parabola) label by up to half a label.
constexpr double kPulledTolerance = 0.6;

using Scene = testing::PlaneFrame;

const Scene& PlaneScene() {
  static const Scene scene =
      testing::RenderPlaneFrame(kWidth, kHeight, kFocal_px, kDepth_m, kBaseline_m, 11);
  return scene;
}

FrameStereoOptions Options() {
  FrameStereoOptions options;
  options.depth_range = DepthRange{kDepthMin_m, kDepthMax_m};
  options.filter_bank.num_orientations = 36;
  options.propagation.temporal_weight = 0;
  return options;
}

DepthPrediction Constant(float depth_m) {
  DepthPrediction p;
  p.depth_m = cv::Mat(kHeight, kWidth, CV_32F, cv::Scalar(depth_m));
  p.near_m = p.depth_m.clone();
  p.far_m = p.depth_m.clone();
  return p;
}

// Share of pixels valid in `a` that have the same depth in `b`.
double ShareSame(const cv::Mat& a, const cv::Mat& b) {
  int same = 0, total = 0;
  for (int y = 0; y < a.rows; ++y) {
    for (int x = 0; x < a.cols; ++x) {
      const float da = a.at<float>(y, x), db = b.at<float>(y, x);
      if (!std::isfinite(da)) continue;
      ++total;
      if (std::isfinite(db) && std::abs(da - db) < 1e-6f) ++same;
    }
  }
  return total > 0 ? static_cast<double>(same) / total : 0.0;
}

double MedianDepth(const cv::Mat& depth) {
  std::vector<float> v;
  for (int y = 0; y < depth.rows; ++y) {
    for (int x = 0; x < depth.cols; ++x) {
      if (std::isfinite(depth.at<float>(y, x))) v.push_back(depth.at<float>(y, x));
    }
  }
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

TEST(FrameStereoPropagation, BandAroundTheTruthGivesTheFullSolvesDepths) {
  const Scene& scene = PlaneScene();
  FrameStereo stereo(scene.rig, Options());
  stereo.SetFrame(scene.images, scene.masks);
  FrameStereoSummary full_summary, band_summary;
  const DepthMap full = stereo.Reconstruct(0, &full_summary);
  const DepthPrediction prediction = Constant(static_cast<float>(kDepth_m));
  const DepthMap banded = stereo.Reconstruct(0, &band_summary, &prediction);
  ASSERT_GT(full_summary.valid_pixels, kWidth * kHeight / 2);
  EXPECT_TRUE(band_summary.propagated);
  EXPECT_EQ(band_summary.predicted_pixels, full_summary.hair_pixels);
  // The band is a fraction of the range: the stages did that share of the work.
  EXPECT_LT(band_summary.label_work_share, 0.4);
  EXPECT_LT(band_summary.mean_band_labels, full_summary.labels / 3.0);
  // Where the full solve's depth is inside the band (within kInBandLabels of the
  // truth) the banded solve gives the same depth; the rest are the full solve's
  // outliers (image borders that adjacent views do not see), which the band excludes.
  const DepthLabels& labels = full.labels;
  int inside = 0, same = 0;
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      const float z = full.depth_m.at<float>(y, x);
      if (!std::isfinite(z) || std::abs(labels.Label(z) - labels.Label(kDepth_m)) > kInBandLabels)
        continue;
      ++inside;
      if (std::abs(banded.depth_m.at<float>(y, x) - z) < 1e-6f) ++same;
    }
  }
  EXPECT_GE(static_cast<double>(inside) / full_summary.valid_pixels, kMinShareSame - 0.02);
  EXPECT_GE(static_cast<double>(same) / inside, kMinShareSame);
}

TEST(FrameStereoPropagation, FallsBackToTheFullRangeWhereThePredictionIsInvalid) {
  const Scene& scene = PlaneScene();
  FrameStereo stereo(scene.rig, Options());
  stereo.SetFrame(scene.images, scene.masks);
  FrameStereoSummary full_summary, none_summary, half_summary;
  const DepthMap full = stereo.Reconstruct(0, &full_summary);
  // No valid prediction anywhere (e.g. the previous frame had no depth): the full solve.
  const DepthPrediction none = Constant(std::numeric_limits<float>::quiet_NaN());
  const DepthMap fallback = stereo.Reconstruct(0, &none_summary, &none);
  EXPECT_EQ(none_summary.predicted_pixels, 0);
  EXPECT_DOUBLE_EQ(none_summary.label_work_share, 1.0);
  EXPECT_EQ(cv::countNonZero((full.depth_m != fallback.depth_m) & (full.depth_m == full.depth_m)),
            0);
  // A hole over the left half: those pixels search the full range and still find the plane.
  DepthPrediction half = Constant(static_cast<float>(kDepth_m));
  half.depth_m(cv::Rect(0, 0, kWidth / 2, kHeight)).setTo(std::numeric_limits<float>::quiet_NaN());
  const DepthMap mixed = stereo.Reconstruct(0, &half_summary, &half);
  EXPECT_EQ(half_summary.predicted_pixels, full_summary.hair_pixels - kWidth / 2 * kHeight);
  EXPECT_GT(half_summary.label_work_share, 0.5);
  EXPECT_GE(ShareSame(full.depth_m, mixed.depth_m), kMinShareSame);
}

TEST(FrameStereoPropagation, TemporalTermPullsTheDepthTowardThePrediction) {
  const Scene& scene = PlaneScene();
  FrameStereoOptions options = Options();
  options.propagation.max_speed_m_per_s = 4.0;  // a band wide enough to hold the truth
  FrameStereo without(scene.rig, options);
  options.propagation.temporal_weight = 1.0;  // per label: dominates the orientation cost
  FrameStereo with(scene.rig, options);
  without.SetFrame(scene.images, scene.masks);
  with.SetFrame(scene.images, scene.masks);
  FrameStereoSummary summary;
  const DepthMap full = without.Reconstruct(0, &summary);
  const DepthLabels& labels = full.labels;
  // A prediction three labels behind the plane.
  const double wrong_m = labels.Depth(labels.Label(kDepth_m) + 3);
  const DepthPrediction prediction = Constant(static_cast<float>(wrong_m));
  const DepthMap free = without.Reconstruct(0, &summary, &prediction);
  const DepthMap pulled = with.Reconstruct(0, &summary, &prediction);
  EXPECT_NEAR(labels.Label(MedianDepth(free.depth_m)), labels.Label(kDepth_m), kLabelFraction);
  EXPECT_NEAR(labels.Label(MedianDepth(pulled.depth_m)), labels.Label(wrong_m), kPulledTolerance);
}

// The occlusion test's use in label propagation: a patch predicted 100 mm behind the
// plane keeps its wrong depth inside its band; once the other views' maps of the plane
// make WidenOccludedPrediction stretch its band to the plane, the patch finds the plane.
TEST(FrameStereoPropagation, AnOccludedPredictionsWidenedBandFindsThePlane) {
  const Scene& scene = PlaneScene();
  FrameStereo stereo(scene.rig, Options());
  stereo.SetFrame(scene.images, scene.masks);
  DepthPrediction prediction = Constant(static_cast<float>(kDepth_m));
  const cv::Rect patch(50, 30, 30, 30);
  const double wrong_m = kDepth_m + 0.1;
  prediction.depth_m(patch).setTo(wrong_m);
  prediction.near_m(patch).setTo(wrong_m);
  prediction.far_m(patch).setTo(wrong_m);
  FrameStereoSummary summary, full_summary;
  const DepthMap kept = stereo.Reconstruct(0, &summary, &prediction);
  const DepthLabels& labels = kept.labels;
  EXPECT_GT(std::abs(labels.Label(MedianDepth(kept.depth_m(patch))) - labels.Label(kDepth_m)), 4.0);

  std::vector<DepthMap> others;
  for (int v = 1; v < static_cast<int>(scene.rig.cameras.size()); ++v) {
    others.push_back(testing::PlaneDepth(scene.rig.cameras[v], kDepth_m));
  }
  std::vector<const DepthMap*> pointers;
  for (const DepthMap& map : others) pointers.push_back(&map);
  EXPECT_EQ(
      WidenOccludedPrediction(OcclusionOptions{}, scene.rig.cameras[0], pointers, &prediction),
      patch.area());
  const DepthMap widened = stereo.Reconstruct(0, &summary, &prediction);
  EXPECT_NEAR(labels.Label(MedianDepth(widened.depth_m(patch))), labels.Label(kDepth_m),
              kLabelFraction);
  // Still a band, not the full range.
  EXPECT_EQ(summary.predicted_pixels, summary.hair_pixels);
  EXPECT_LT(summary.label_work_share, 0.5);
}

}  // namespace
}  // namespace hair4d
