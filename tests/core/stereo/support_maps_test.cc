// Support views of the free-space check with one reference view (support_maps.h):
// the downsampled cameras, the options at the lower resolution, the support maps of a
// textured plane, and the check they feed.
#include "core/stereo/support_maps.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "core/stereo/depth_ordering.h"
#include "core/stereo/view_support.h"
#include "core/util/error.h"
#include "tests/core/stereo/plane_scene.h"

namespace hair4d {
namespace {

constexpr int kWidth = 160;
constexpr int kHeight = 120;
constexpr double kFocal_px = 260;
constexpr double kBaseline_m = 0.15;
constexpr double kDepth_m = 0.6;

FrameStereoOptions PlaneOptions() {
  FrameStereoOptions options;
  options.depth_range = DepthRange{0.45, 0.8};
  options.filter_bank.num_orientations = 36;
  return options;
}

// The full-resolution orientation pyramids of `scene`, as the reference's FrameStereo
// makes them.
std::vector<OrientationPyramid> FullPyramids(const testing::PlaneFrame& scene) {
  FrameStereo stereo(scene.rig, PlaneOptions());
  stereo.SetFrame(scene.images, scene.masks);
  return stereo.pyramids();
}

// Depth along `camera`'s optical axis of the plane z = kDepth_m at pixel (x, y).
double PlaneDepth(const Camera& camera, int x, int y) {
  const Eigen::Vector3d ray_cam((x - camera.cx) / camera.fx, (y - camera.cy) / camera.fy, 1.0);
  const Eigen::Vector3d ray = camera.R.transpose() * ray_cam;
  const double lambda = (kDepth_m - camera.Center().z()) / ray.z();
  return lambda;  // ray_cam has z = 1, so the scale is the depth
}

TEST(DownsampledCamera, ProjectsAtTheFullResolutionPixelOverTwoToTheLevel) {
  const Camera full = testing::PlaneRig(161, 121, kFocal_px, kDepth_m, kBaseline_m)[1];
  for (int level = 1; level <= 3; ++level) {
    const Camera small = DownsampledCamera(full, level);
    const int step = 1 << level;
    EXPECT_EQ(small.width, (161 + step - 1) / step);
    EXPECT_EQ(small.height, (121 + step - 1) / step);
    EXPECT_TRUE(small.R.isApprox(full.R));
    for (const Eigen::Vector3d& point :
         {Eigen::Vector3d(0.01, -0.02, kDepth_m), Eigen::Vector3d(-0.05, 0.03, kDepth_m + 0.1)}) {
      const Eigen::Vector2d a = *full.Project(point), b = *small.Project(point);
      EXPECT_NEAR(b.x(), a.x() / step, 1e-9);
      EXPECT_NEAR(b.y(), a.y() / step, 1e-9);
    }
  }
  // The same size rule as cv::pyrDown, applied level after level.
  cv::Mat image(121, 161, CV_8UC3, cv::Scalar(0)), smaller;
  cv::pyrDown(image, smaller);
  cv::pyrDown(smaller, smaller);
  EXPECT_EQ(smaller.cols, DownsampledCamera(full, 2).width);
  EXPECT_EQ(smaller.rows, DownsampledCamera(full, 2).height);
}

TEST(DownsampledCamera, MatchesTheImageThatPyrDownMakes) {
  // A camera rendered directly at half resolution agrees with pyrDown of the full
  // render better than the same camera shifted by half a pixel does.
  const Camera full = testing::PlaneRig(kWidth, kHeight, kFocal_px, kDepth_m, kBaseline_m)[2];
  const cv::Mat texture = testing::NoiseTexture(5);
  cv::Mat reduced;
  cv::pyrDown(testing::RenderPlane(full, texture, kDepth_m), reduced);
  const Camera small = DownsampledCamera(full, 1);
  Camera shifted = small;
  shifted.cx += 0.5;
  shifted.cy += 0.5;
  const cv::Rect inner(4, 4, small.width - 8, small.height - 8);
  const double right =
      cv::norm(reduced(inner), testing::RenderPlane(small, texture, kDepth_m)(inner), cv::NORM_L1);
  const double wrong = cv::norm(
      reduced(inner), testing::RenderPlane(shifted, texture, kDepth_m)(inner), cv::NORM_L1);
  EXPECT_LT(right, 0.6 * wrong) << right << " vs " << wrong;
}

TEST(SupportStereoOptions, ShrinksPixelWindowsWithTheLevelAndUsesTheSupportOptimizer) {
  FrameStereoOptions options;
  options.ncc_cost.window_radius_px = 4;
  options.aggregation.radius_px = 7;
  options.optimizer = Optimizer::kMrf;
  SupportMapOptions support;
  support.level = 1;
  FrameStereoOptions out = SupportStereoOptions(options, support);
  EXPECT_EQ(out.ncc_cost.window_radius_px, 2);
  EXPECT_EQ(out.aggregation.radius_px, 4);
  EXPECT_EQ(out.optimizer, Optimizer::kWinnerTakeAll);
  EXPECT_EQ(out.data_term, options.data_term);
  EXPECT_EQ(out.ncc_weight, options.ncc_weight);
  support.level = 3;
  support.optimizer = Optimizer::kMrf;
  out = SupportStereoOptions(options, support);
  EXPECT_EQ(out.ncc_cost.window_radius_px, 1);
  EXPECT_EQ(out.aggregation.radius_px, 1);
  EXPECT_EQ(out.optimizer, Optimizer::kMrf);
  support.level = 0;
  out = SupportStereoOptions(options, support);
  EXPECT_EQ(out.ncc_cost.window_radius_px, 4);
  EXPECT_EQ(out.aggregation.radius_px, 7);
}

TEST(SupportMaps, TakeTheirOrientationFieldsFromTheFullResolutionPyramid) {
  const testing::PlaneFrame scene =
      testing::RenderPlaneFrame(kWidth, kHeight, kFocal_px, kDepth_m, kBaseline_m, 11);
  const FrameStereoOptions options = PlaneOptions();
  const std::vector<OrientationPyramid> full = FullPyramids(scene);
  ASSERT_EQ(full[1].num_levels(), options.orientation.num_levels);
  SupportMaps support(scene.rig, options, SupportMapOptions{});
  // Blank the left half of camera 1's full-resolution fields and masks: camera 1's
  // support map then has no hair there although its image is unchanged: the map
  // takes its mask (level 1 of the full pyramid) from the given pyramids.
  std::vector<OrientationPyramid> edited = full;
  for (OrientationField& field : edited[1].levels) {
    field.mask = field.mask.clone();
    field.mask.colRange(0, field.mask.cols / 2).setTo(0);
    for (cv::Mat* m : {&field.re, &field.im, &field.confidence}) {
      *m = m->clone();
      m->colRange(0, m->cols / 2).setTo(0);
    }
  }
  const std::vector<DepthMap> maps = support.Reconstruct(scene.images, edited, 0);
  const DepthMap& left = maps[0];
  int valid_left = 0, valid_right = 0;
  for (int y = 0; y < left.height(); ++y) {
    for (int x = 0; x < left.width(); ++x) {
      if (left.Valid(x, y)) (x < left.width() / 2 - 2 ? valid_left : valid_right)++;
    }
  }
  EXPECT_EQ(valid_left, 0);
  EXPECT_GT(valid_right, left.width() * left.height() / 4);
  // The other cameras keep their whole maps.
  int valid_other = 0;
  for (int y = 0; y < maps[1].height(); ++y) {
    for (int x = 0; x < maps[1].width() / 2 - 2; ++x) valid_other += maps[1].Valid(x, y);
  }
  EXPECT_GT(valid_other, maps[1].width() * maps[1].height() / 4);
}

TEST(SupportMaps, MapsEveryOtherCameraAtHalfResolutionOnTheTrueSurface) {
  const testing::PlaneFrame scene =
      testing::RenderPlaneFrame(kWidth, kHeight, kFocal_px, kDepth_m, kBaseline_m, 11);
  SupportMaps support(scene.rig, PlaneOptions(), SupportMapOptions{});
  const std::vector<DepthMap> maps = support.Reconstruct(scene.images, FullPyramids(scene), 0);
  ASSERT_EQ(maps.size(), 3u);
  for (size_t i = 0; i < maps.size(); ++i) {
    const DepthMap& map = maps[i];
    EXPECT_EQ(map.camera.name, scene.rig.cameras[i + 1].name);
    ASSERT_EQ(map.width(), kWidth / 2);
    ASSERT_EQ(map.height(), kHeight / 2);
    EXPECT_DOUBLE_EQ(map.camera.fx, kFocal_px / 2);
    int valid = 0, close = 0;
    for (int y = 0; y < map.height(); ++y) {
      for (int x = 0; x < map.width(); ++x) {
        if (!map.Valid(x, y)) continue;
        ++valid;
        if (std::abs(map.depth_m.at<float>(y, x) - PlaneDepth(map.camera, x, y)) < 0.01) ++close;
      }
    }
    EXPECT_GT(valid, map.width() * map.height() / 2) << map.camera.name;
    EXPECT_GT(close, 0.8 * valid) << map.camera.name << ": " << close << " of " << valid;
  }
}

// Predictions of views 0, 1 and 2 of `support` at the true plane depth plus `offset_m`;
// none for view 3.
std::vector<DepthPrediction> PlanePredictions(const SupportMaps& support, double offset_m) {
  std::vector<DepthPrediction> predictions(support.rig().cameras.size());
  for (int v : {0, 1, 2}) {
    const Camera& camera = support.rig().cameras[v];
    DepthPrediction& p = predictions[v];
    p.depth_m = cv::Mat(camera.height, camera.width, CV_32F);
    for (int y = 0; y < camera.height; ++y) {
      for (int x = 0; x < camera.width; ++x) {
        p.depth_m.at<float>(y, x) = static_cast<float>(PlaneDepth(camera, x, y) + offset_m);
      }
    }
    p.near_m = p.depth_m - 0.005;
    p.far_m = p.depth_m + 0.005;
  }
  return predictions;
}

TEST(SupportMaps, PropagateFromAPredictionInABandOfLabels) {
  const testing::PlaneFrame scene =
      testing::RenderPlaneFrame(kWidth, kHeight, kFocal_px, kDepth_m, kBaseline_m, 11);
  SupportMapOptions every_frame;
  every_frame.solve_interval = 1;
  SupportMaps support(scene.rig, PlaneOptions(), every_frame);
  // Predictions of views 1 and 2 at the true plane depth; none for view 3 (full
  // range) and the reference's entry ignored.
  const std::vector<DepthPrediction> predictions = PlanePredictions(support, 0.0);
  std::vector<FrameStereoSummary> summaries;
  const std::vector<DepthMap> maps =
      support.Reconstruct(scene.images, FullPyramids(scene), 0, predictions, &summaries);
  ASSERT_EQ(maps.size(), 3u);
  ASSERT_EQ(summaries.size(), 3u);
  for (int i : {0, 1}) {
    EXPECT_TRUE(summaries[i].propagated);
    EXPECT_LT(summaries[i].label_work_share, 0.5) << i;
    int valid = 0, close = 0;
    for (int y = 0; y < maps[i].height(); ++y) {
      for (int x = 0; x < maps[i].width(); ++x) {
        if (!maps[i].Valid(x, y)) continue;
        ++valid;
        if (std::abs(maps[i].depth_m.at<float>(y, x) - PlaneDepth(maps[i].camera, x, y)) < 0.01)
          ++close;
      }
    }
    EXPECT_GT(close, 0.9 * valid) << i;
  }
  EXPECT_FALSE(summaries[2].propagated);
  EXPECT_DOUBLE_EQ(summaries[2].label_work_share, 1.0);
  std::vector<DepthPrediction> wrong_size = predictions;
  wrong_size[1].depth_m = cv::Mat(5, 5, CV_32F, cv::Scalar(kDepth_m));
  EXPECT_THROW(support.Reconstruct(scene.images, FullPyramids(scene), 0, wrong_size),
               MismatchError);
  std::vector<DepthPrediction> two(2);
  EXPECT_THROW(support.Reconstruct(scene.images, FullPyramids(scene), 0, two), MismatchError);
}

TEST(SupportMaps, CarryPredictedMapsForwardBetweenSolves) {
  const testing::PlaneFrame scene =
      testing::RenderPlaneFrame(kWidth, kHeight, kFocal_px, kDepth_m, kBaseline_m, 11);
  SupportMaps support(scene.rig, PlaneOptions(), SupportMapOptions{});  // every 3rd frame
  // Predictions 30 mm behind the plane: a solved map moves back onto the plane only
  // as far as its band reaches, a carried one stays at the prediction exactly.
  const std::vector<DepthPrediction> predictions = PlanePredictions(support, 0.03);
  const std::vector<OrientationPyramid> pyramids = FullPyramids(scene);
  for (int frame : {2, 3}) {
    std::vector<FrameStereoSummary> summaries;
    const std::vector<DepthMap> maps =
        support.Reconstruct(scene.images, pyramids, 0, predictions, &summaries, frame);
    ASSERT_EQ(maps.size(), 3u);
    for (int v = 1; v <= 3; ++v) {
      const bool has_prediction = v <= 2;
      const bool solved = support.Solves(frame, v, has_prediction);
      EXPECT_EQ(solved, !has_prediction || (frame + v) % 3 == 0) << frame << " " << v;
      const DepthMap& map = maps[v - 1];
      double max_gap = 0;
      for (int y = 0; y < map.height(); ++y) {
        for (int x = 0; x < map.width(); ++x) {
          if (!map.Valid(x, y) || !has_prediction) continue;
          max_gap = std::max(max_gap,
                             static_cast<double>(std::abs(map.depth_m.at<float>(y, x) -
                                                          predictions[v].depth_m.at<float>(y, x))));
        }
      }
      if (solved) {
        EXPECT_GT(summaries[v - 1].seconds.size(), 0u) << frame << " " << v;
        if (has_prediction) {
          EXPECT_GT(max_gap, 0.004) << frame << " " << v;
        }
      } else {
        EXPECT_TRUE(summaries[v - 1].propagated);
        EXPECT_TRUE(summaries[v - 1].seconds.empty());
        EXPECT_EQ(summaries[v - 1].valid_pixels, map.width() * map.height());
        EXPECT_EQ(max_gap, 0.0) << frame << " " << v;
        EXPECT_EQ(cv::countNonZero(map.confidence == 1.0f), map.width() * map.height());
      }
    }
  }
  // A carried map keeps only the pixels of the view's mask.
  std::vector<OrientationPyramid> cropped = pyramids;
  for (OrientationField& field : cropped[2].levels) {
    field.mask = field.mask.clone();
    field.mask.rowRange(0, field.mask.rows / 2).setTo(0);
  }
  const std::vector<DepthMap> maps =
      support.Reconstruct(scene.images, cropped, 0, predictions, nullptr, 0);
  ASSERT_FALSE(support.Solves(0, 2, true));
  EXPECT_FALSE(maps[1].Valid(10, 5));
  EXPECT_TRUE(maps[1].Valid(10, maps[1].height() - 5));
  SupportMapOptions bad;
  bad.solve_interval = 0;
  EXPECT_THROW(SupportMaps(scene.rig, PlaneOptions(), bad), OptionsError);
}

TEST(SupportMaps, FeedTheFreeSpaceCheckThatDropsAFloatingPatchAndKeepsThePlane) {
  const testing::PlaneFrame scene =
      testing::RenderPlaneFrame(kWidth, kHeight, kFocal_px, kDepth_m, kBaseline_m, 11);
  SupportMaps support(scene.rig, PlaneOptions(), SupportMapOptions{});
  const std::vector<DepthMap> maps = support.Reconstruct(scene.images, FullPyramids(scene), 0);
  // The reference map: the true plane, with a patch 120 mm in front of it.
  DepthMap reference;
  reference.camera = scene.rig.cameras[0];
  reference.depth_m = cv::Mat(kHeight, kWidth, CV_32F, cv::Scalar(kDepth_m));
  reference.confidence = cv::Mat(kHeight, kWidth, CV_32F, cv::Scalar(1));
  const cv::Rect patch(70, 50, 20, 20);
  reference.depth_m(patch).setTo(kDepth_m - 0.12);
  std::vector<const DepthMap*> others;
  for (const DepthMap& map : maps) others.push_back(&map);
  FreeSpaceOptions options;
  options.min_gap_m = 0.04;
  const FreeSpaceSummary summary = CheckFreeSpace(options, others, &reference);
  EXPECT_EQ(summary.checked_pixels, kWidth * kHeight);
  int patch_dropped = 0, plane_dropped = 0;
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      if (reference.Valid(x, y)) continue;
      (patch.contains(cv::Point(x, y)) ? patch_dropped : plane_dropped)++;
    }
  }
  EXPECT_GT(patch_dropped, 0.9 * patch.area()) << patch_dropped;
  EXPECT_LT(plane_dropped, 0.02 * (kWidth * kHeight - patch.area())) << plane_dropped;
}

TEST(SupportMaps, RejectsABadLevelAndFramesThatDoNotFitTheRig) {
  const testing::PlaneFrame scene =
      testing::RenderPlaneFrame(64, 48, 100, kDepth_m, kBaseline_m, 3);
  SupportMapOptions bad;
  bad.level = 4;
  try {
    SupportMaps support(scene.rig, PlaneOptions(), bad);
    FAIL() << "level 4 accepted";
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find("SupportMapOptions.level"), std::string::npos) << e.what();
  }
  SupportMaps support(scene.rig, PlaneOptions(), SupportMapOptions{});
  std::vector<cv::Mat> three(scene.images.begin(), scene.images.begin() + 3);
  EXPECT_THROW(support.Reconstruct(three, FullPyramids(scene), 0), MismatchError);
  std::vector<cv::Mat> images = scene.images;
  cv::resize(images[2], images[2], cv::Size(32, 24));
  try {
    support.Reconstruct(images, FullPyramids(scene), 0);
    FAIL() << "a 32x24 image accepted";
  } catch (const MismatchError& e) {
    EXPECT_NE(std::string(e.what()).find("camera 'right'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("32x24"), std::string::npos) << e.what();
  }
  std::vector<OrientationPyramid> pyramids = FullPyramids(scene);
  pyramids.pop_back();
  EXPECT_THROW(support.Reconstruct(scene.images, pyramids, 0), MismatchError);
  pyramids = FullPyramids(scene);
  pyramids[1].levels.erase(pyramids[1].levels.begin());  // level 0 no longer the image's size
  EXPECT_THROW(support.Reconstruct(scene.images, pyramids, 0), MismatchError);
}

}  // namespace
}  // namespace hair4d
