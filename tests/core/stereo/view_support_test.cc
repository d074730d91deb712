#include "core/stereo/view_support.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

#include "core/orientation/filter_bank.h"
#include "core/orientation/orientation_field.h"
#include "core/stereo/support_maps.h"
#include "core/util/error.h"
#include "tests/core/stereo/plane_scene.h"

namespace hair4d {
namespace {

using testing::KeptShare;
using testing::PlaneDepth;
using testing::PlaneRig;
using testing::RenderPlane;
using testing::StrandTexture;

constexpr int kWidth = 200;
constexpr int kHeight = 150;
constexpr double kFocal_px = 320;
constexpr double kBaseline_m = 0.15;
constexpr double kDepth_m = 0.6;
// Reference pixels at the true depth with a supporting view (per-view cost <= 0.5);
// measured 1.0 on this scene.
constexpr double kMinKeptAtTruth = 0.95;

struct Scene {
  std::vector<Camera> cameras;
  std::vector<OrientationPyramid> pyramids;
};

// Strand plane z = kDepth_m seen by the 4 cameras of PlaneRig (full masks).
Scene MakeScene() {
  static const FilterBank bank{FilterBankOptions{}};
  static const cv::Mat texture = StrandTexture(21);
  Scene scene;
  scene.cameras = PlaneRig(kWidth, kHeight, kFocal_px, kDepth_m, kBaseline_m);
  for (const Camera& camera : scene.cameras) {
    scene.pyramids.push_back(ComputeOrientationPyramid(RenderPlane(camera, texture, kDepth_m),
                                                       cv::Mat(), bank, OrientationFieldOptions{}));
  }
  return scene;
}

// Clears view j's level-0 mask wherever it sees a point of the plane that the
// reference sees in `region` or within 2 px of it (as if skin in front of the hair hid it
// from view j; the margin covers nearest-pixel rounding in both directions).
void HideFromView(const cv::Rect& region, int j, Scene* scene) {
  const Camera& ref = scene->cameras[0];
  const Camera& view = scene->cameras[j];
  cv::Mat& mask = scene->pyramids[j].levels[0].mask;
  for (int y = 0; y < view.height; ++y) {
    for (int x = 0; x < view.width; ++x) {
      const Eigen::Vector3d ray = view.BackProject(Eigen::Vector2d(x, y), 1.0) - view.Center();
      const Eigen::Vector3d point =
          view.Center() + ray * ((kDepth_m - view.Center().z()) / ray.z());
      const auto in_ref = ref.Project(point);
      if (!in_ref) continue;
      const cv::Point p(static_cast<int>(std::lround(in_ref->x())),
                        static_cast<int>(std::lround(in_ref->y())));
      const cv::Rect grown(region.x - 2, region.y - 2, region.width + 4, region.height + 4);
      if (grown.contains(p)) mask.at<uchar>(y, x) = 0;
    }
  }
}

DepthMap ConstantDepth(const Camera& camera, double depth_m) {
  DepthMap map;
  map.camera = camera;
  map.depth_m = cv::Mat(camera.height, camera.width, CV_32F, cv::Scalar(depth_m));
  map.confidence = cv::Mat(camera.height, camera.width, CV_32F, cv::Scalar(1));
  return map;
}

// The regions keep a margin from the image border, where views 1–3 leave the frame.
const cv::Rect kSeenByNoOther(30, 40, 40, 70);
const cv::Rect kSeenByOneOther(80, 40, 40, 70);
const cv::Rect kSeenByAll(130, 40, 40, 70);

TEST(ViewSupport, DropsPixelsOnlyTheReferenceSeesAndKeepsPixelsAnotherViewConfirms) {
  Scene scene = MakeScene();
  for (int j = 1; j <= 3; ++j) HideFromView(kSeenByNoOther, j, &scene);
  for (int j = 2; j <= 3; ++j) HideFromView(kSeenByOneOther, j, &scene);  // only view 1 sees it
  ViewSupportOptions options;
  options.enabled = true;

  DepthMap depth = ConstantDepth(scene.cameras[0], kDepth_m);
  const ViewSupportSummary summary =
      CheckViewSupport(options, OrientationCostOptions{}, scene.cameras, scene.pyramids, 0, &depth);
  EXPECT_EQ(summary.checked_pixels, kWidth * kHeight);
  std::cout << "kept at the true depth: seen by one other view "
            << KeptShare(depth, kSeenByOneOther) << ", by all " << KeptShare(depth, kSeenByAll)
            << "\n";
  EXPECT_EQ(KeptShare(depth, kSeenByNoOther), 0.0);
  EXPECT_GE(KeptShare(depth, kSeenByOneOther), kMinKeptAtTruth);
  EXPECT_GE(KeptShare(depth, kSeenByAll), kMinKeptAtTruth);
  EXPECT_GE(summary.outside_mask_pixels, kSeenByNoOther.area());
  EXPECT_LE(summary.outside_mask_pixels, summary.dropped_pixels);

  // Two supporting views required: the pixels only view 1 sees go as well.
  options.min_views = 2;
  depth = ConstantDepth(scene.cameras[0], kDepth_m);
  CheckViewSupport(options, OrientationCostOptions{}, scene.cameras, scene.pyramids, 0, &depth);
  EXPECT_EQ(KeptShare(depth, kSeenByNoOther), 0.0);
  EXPECT_LE(KeptShare(depth, kSeenByOneOther), 1.0 - kMinKeptAtTruth);
  EXPECT_GE(KeptShare(depth, kSeenByAll), kMinKeptAtTruth);
}

TEST(ViewSupport, CostThresholdDropsPixelsWhoseOnlyMaskSupportDisagrees) {
  Scene scene = MakeScene();
  for (int j = 2; j <= 3; ++j) HideFromView(kSeenByOneOther, j, &scene);  // only view 1 sees it
  // View 1's orientations turned by 90° (O → −O): its mask still holds the points, but
  // its strands cross the reference's (per-view cost about 2·F, truncated at T_d).
  for (OrientationField& level : scene.pyramids[1].levels) {
    level.re = -level.re;
    level.im = -level.im;
  }
  ViewSupportOptions options;
  options.enabled = true;
  DepthMap depth = ConstantDepth(scene.cameras[0], kDepth_m);
  CheckViewSupport(options, OrientationCostOptions{}, scene.cameras, scene.pyramids, 0, &depth);
  EXPECT_LE(KeptShare(depth, kSeenByOneOther), 1.0 - kMinKeptAtTruth);
  EXPECT_GE(KeptShare(depth, kSeenByAll), kMinKeptAtTruth);  // views 2 and 3 agree there

  options.max_view_cost.reset();  // masks only: view 1's mask is enough
  depth = ConstantDepth(scene.cameras[0], kDepth_m);
  CheckViewSupport(options, OrientationCostOptions{}, scene.cameras, scene.pyramids, 0, &depth);
  EXPECT_EQ(KeptShare(depth, kSeenByOneOther), 1.0);
  EXPECT_EQ(KeptShare(depth, kSeenByAll), 1.0);
}

TEST(ViewSupport, SkipsInvalidPixelsAndRejectsMismatchedInputs) {
  const Scene scene = MakeScene();
  DepthMap depth = ConstantDepth(scene.cameras[0], kDepth_m);
  depth.depth_m.setTo(std::numeric_limits<float>::quiet_NaN());
  const ViewSupportSummary summary =
      CheckViewSupport({}, OrientationCostOptions{}, scene.cameras, scene.pyramids, 0, &depth);
  EXPECT_EQ(summary.checked_pixels, 0);
  EXPECT_EQ(summary.dropped_pixels, 0);

  const std::vector<OrientationPyramid> too_few(scene.pyramids.begin(), scene.pyramids.begin() + 3);
  EXPECT_THROW(CheckViewSupport({}, {}, scene.cameras, too_few, 0, &depth), MismatchError);
  EXPECT_THROW(CheckViewSupport({}, {}, scene.cameras, scene.pyramids, 4, &depth), MismatchError);
  DepthMap small = ConstantDepth(scene.cameras[0], kDepth_m);
  small.depth_m = cv::Mat(10, 10, CV_32F, cv::Scalar(kDepth_m));
  try {
    CheckViewSupport({}, {}, scene.cameras, scene.pyramids, 0, &small);
    FAIL() << "expected MismatchError";
  } catch (const MismatchError& e) {
    EXPECT_NE(std::string(e.what()).find("10x10"), std::string::npos) << e.what();
  }
}

void ExpectOptionsError(const ViewSupportOptions& options, const std::string& field,
                        const std::string& value) {
  try {
    options.Validate();
    FAIL() << "expected OptionsError for " << field;
  } catch (const OptionsError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("ViewSupportOptions." + field), std::string::npos) << message;
    EXPECT_NE(message.find(value), std::string::npos) << message;
  }
}

TEST(ViewSupportOptions, ValidateNamesFieldValueAndRule) {
  ViewSupportOptions o;
  EXPECT_NO_THROW(o.Validate());
  o.max_view_cost.reset();
  EXPECT_NO_THROW(o.Validate());
  o.max_view_cost = 0.0;
  ExpectOptionsError(o, "max_view_cost", "0");
  o.max_view_cost = 2.5;
  ExpectOptionsError(o, "max_view_cost", "2.5");
  o = {};
  o.min_views = 0;
  ExpectOptionsError(o, "min_views", "0");
  o.min_views = 17;
  ExpectOptionsError(o, "min_views", "17");
}

}  // namespace
}  // namespace hair4d
