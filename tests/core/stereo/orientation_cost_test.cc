#include "core/stereo/orientation_cost.h"

#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "core/orientation/filter_bank.h"
#include "core/orientation/orientation_field.h"
#include "core/stereo/aggregation.h"
#include "core/stereo/label_range.h"
#include "core/util/error.h"
#include "tests/core/stereo/plane_scene.h"

namespace hair4d {
namespace {

using testing::PlaneRig;
using testing::RenderPlane;
using testing::RolledCamera;
using testing::ShareAtLabel;
using testing::StrandTexture;

constexpr int kWidth = 200;
constexpr int kHeight = 150;
constexpr double kFocal_px = 320;
constexpr double kBaseline_m = 0.15;
constexpr int kTrueLabel = 18;
constexpr int kLabelTolerance = 1;
// Shares of reference pixels whose cost minimum is at the true label ±1
// (measured: raw ~0.8, guided ~0.97 on this scene).
constexpr double kMinShareRaw = 0.7;
constexpr double kMinShareAggregated = 0.9;
constexpr double kMaxRollError_rad = 1e-6;

struct Scene {
  std::vector<Camera> cameras;
  DepthLabels labels;
  double depth_m = 0;
  std::vector<OrientationPyramid> pyramids;
};

const FilterBank& Bank() {
  static const FilterBank bank(FilterBankOptions{});
  return bank;
}

// Strand plane at the depth of label kTrueLabel of [0.45, 0.8] m.
Scene MakeScene(double roll_of_camera_1_rad = 0) {
  Scene scene;
  scene.labels.depth_min_m = 0.45;
  scene.labels.depth_max_m = 0.8;
  scene.labels.count = 40;
  scene.depth_m = scene.labels.Depth(kTrueLabel);
  scene.cameras = PlaneRig(kWidth, kHeight, kFocal_px, scene.depth_m, kBaseline_m);
  if (roll_of_camera_1_rad != 0) {
    scene.cameras[1] = RolledCamera(scene.cameras[1], roll_of_camera_1_rad);
  }
  static const cv::Mat texture = StrandTexture(21);
  for (const Camera& camera : scene.cameras) {
    scene.pyramids.push_back(ComputeOrientationPyramid(
        RenderPlane(camera, texture, scene.depth_m), cv::Mat(), Bank(), OrientationFieldOptions{}));
  }
  return scene;
}

TEST(OrientationCost, MinimumAtTrueDepthOnStrandPlane) {
  const Scene scene = MakeScene();
  const MatchingCost cost =
      ComputeOrientationCost(scene.cameras, scene.pyramids, 0, scene.labels, {});
  ASSERT_EQ(cost.volume.num_labels(), scene.labels.count);
  ASSERT_EQ(cost.volume.width(), kWidth);
  ASSERT_EQ(cost.valid.size(), cv::Size(kWidth, kHeight));
  const double raw = ShareAtLabel(cost.volume, cost.valid, kTrueLabel, kLabelTolerance);
  EXPECT_GT(raw, kMinShareRaw);

  MatchingCost aggregated = cost;
  AggregationOptions guided_options;  // ALGORITHM.md's guided filter, r = 7
  guided_options.method = AggregationMethod::kGuided;
  guided_options.radius_px = 7;
  AggregateCost(scene.pyramids[0].levels[0].re, scene.pyramids[0].levels[0].im, cost.valid,
                guided_options, &aggregated.volume);
  const double guided = ShareAtLabel(aggregated.volume, cost.valid, kTrueLabel, kLabelTolerance);
  EXPECT_GT(guided, kMinShareAggregated);
  RecordProperty("share_raw", std::to_string(raw));
  RecordProperty("share_guided", std::to_string(guided));
  std::cout << "share at true label +-1: raw " << raw << ", guided " << guided << "\n";
}

TEST(OrientationCost, CostsLieInZeroToTruncation) {
  const Scene scene = MakeScene();
  OrientationCostOptions options;
  options.truncation = 0.7;
  const MatchingCost cost =
      ComputeOrientationCost(scene.cameras, scene.pyramids, 0, scene.labels, options);
  for (size_t i = 0; i < cost.volume.slice_size() * cost.volume.num_labels(); ++i) {
    ASSERT_GE(cost.volume.data()[i], 0.0f);
    ASSERT_LE(cost.volume.data()[i], 0.7f + 1e-6f);
  }
}

TEST(OrientationCost, RollCompensationKeepsMinimumWhenCameraTurnsAboutItsAxis) {
  const Scene upright = MakeScene();
  const Scene rolled = MakeScene(0.5);  // camera 1 turned by ~29°
  OrientationCostOptions options;
  options.adjacent_views = {1, 2};  // the rolled view must count
  options.views_kept = 2;
  options.plane_jacobian = false;  // one roll per pair
  const MatchingCost a =
      ComputeOrientationCost(upright.cameras, upright.pyramids, 0, upright.labels, options);
  const MatchingCost b =
      ComputeOrientationCost(rolled.cameras, rolled.pyramids, 0, rolled.labels, options);
  const double share_upright = ShareAtLabel(a.volume, a.valid, kTrueLabel, kLabelTolerance);
  const double share_rolled = ShareAtLabel(b.volume, b.valid, kTrueLabel, kLabelTolerance);
  EXPECT_GT(share_rolled, kMinShareRaw);
  EXPECT_NEAR(share_rolled, share_upright, 0.1);
  // Without compensation the rolled pair no longer matches.
  options.roll_compensation = false;
  const MatchingCost c =
      ComputeOrientationCost(rolled.cameras, rolled.pyramids, 0, rolled.labels, options);
  EXPECT_LT(ShareAtLabel(c.volume, c.valid, kTrueLabel, kLabelTolerance), share_rolled - 0.2);
  // The per-(p, k) plane Jacobian compensates the roll as well.
  options.plane_jacobian = true;
  const MatchingCost d =
      ComputeOrientationCost(rolled.cameras, rolled.pyramids, 0, rolled.labels, options);
  EXPECT_NEAR(ShareAtLabel(d.volume, d.valid, kTrueLabel, kLabelTolerance), share_rolled, 0.1);
}

// One-level orientation field of `camera` seeing the plane z = depth_m (world =
// reference frame) covered by strands with the 3D tangent (cos φ, sin φ, 0),
// φ = 0.3 + 3·X_x: the exact projected orientation per pixel, confidence 1.
OrientationPyramid AnalyticPlanePyramid(const Camera& camera, double depth_m) {
  OrientationField f;
  f.re.create(camera.height, camera.width, CV_32F);
  f.im.create(camera.height, camera.width, CV_32F);
  f.theta.create(camera.height, camera.width, CV_32F);
  f.confidence = cv::Mat(camera.height, camera.width, CV_32F, cv::Scalar(1));
  f.mask = cv::Mat(camera.height, camera.width, CV_8U, cv::Scalar(255));
  const Eigen::Vector3d centre = camera.Center();
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      const Eigen::Vector3d ray = camera.BackProject(Eigen::Vector2d(x, y), 1.0) - centre;
      const Eigen::Vector3d point = centre + ray * ((depth_m - centre.z()) / ray.z());
      const double phi = 0.3 + 3.0 * point.x();
      const Eigen::Vector3d tangent(std::cos(phi), std::sin(phi), 0);
      const Eigen::Vector2d d =
          *camera.Project(point + 1e-5 * tangent) - *camera.Project(point - 1e-5 * tangent);
      double theta = std::atan2(d.y(), d.x());
      if (theta < 0) theta += M_PI;
      f.theta.at<float>(y, x) = static_cast<float>(theta);
      f.re.at<float>(y, x) = static_cast<float>(std::cos(2 * theta));
      f.im.at<float>(y, x) = static_cast<float>(std::sin(2 * theta));
    }
  }
  OrientationPyramid pyramid;
  pyramid.levels.push_back(f);
  return pyramid;
}

TEST(OrientationCost, PlaneJacobianMatchesStrandsUnderStrongPerspective) {
  // Reference and one strongly convergent view (~45°) of a fronto-parallel strand
  // plane: one roll per pair cannot follow the perspective change of the projected
  // orientations across the image, the per-(p, k) plane Jacobian can.
  constexpr double kDepth_m = 0.6;
  constexpr double kMaxMeanCostJacobian = 0.02;  // bilinear sampling of a smooth field
  constexpr double kMinMeanCostRoll = 0.1;       // measured 0.26 (Jacobian: 6e-5)
  const Eigen::Vector3d target(0, 0, kDepth_m);
  const Eigen::Vector3d up(0, -1, 0);
  const std::vector<Camera> cameras = {
      LookAtCamera("ref", kWidth, kHeight, kFocal_px, Eigen::Vector3d::Zero(), target, up),
      LookAtCamera("side", kWidth, kHeight, kFocal_px, Eigen::Vector3d(0.5, -0.25, 0.1), target,
                   up)};
  const std::vector<OrientationPyramid> pyramids = {AnalyticPlanePyramid(cameras[0], kDepth_m),
                                                    AnalyticPlanePyramid(cameras[1], kDepth_m)};
  DepthLabels labels;  // label 20 (the middle one in inverse depth) at the plane
  labels.depth_max_m = 0.8;
  labels.count = 41;
  labels.depth_min_m = 1.0 / (2.0 / kDepth_m - 1.0 / labels.depth_max_m);
  const int true_label = 20;
  ASSERT_NEAR(labels.Depth(true_label), kDepth_m, 1e-9);
  OrientationCostOptions options;
  options.level_weights = {1};
  options.epipolar_weighting = false;
  auto mean_cost_at_truth = [&](bool plane_jacobian) {
    options.plane_jacobian = plane_jacobian;
    const MatchingCost cost = ComputeOrientationCost(cameras, pyramids, 0, labels, options);
    double sum = 0;
    int count = 0;
    for (int y = 0; y < kHeight; ++y) {
      for (int x = 0; x < kWidth; ++x) {
        const auto in_side =
            cameras[1].Project(cameras[0].BackProject(Eigen::Vector2d(x, y), kDepth_m));
        if (!in_side || in_side->x() < 1 || in_side->y() < 1 || in_side->x() > kWidth - 2 ||
            in_side->y() > kHeight - 2) {
          continue;
        }
        sum += cost.volume.at(true_label, y, x);
        ++count;
      }
    }
    EXPECT_GT(count, kWidth * kHeight / 4);
    return sum / std::max(count, 1);
  };
  const double jacobian = mean_cost_at_truth(true);
  const double roll = mean_cost_at_truth(false);
  std::cout << "mean cost at the true depth: plane Jacobian " << jacobian << ", roll " << roll
            << "\n";
  EXPECT_LT(jacobian, kMaxMeanCostJacobian);
  EXPECT_GT(roll, kMinMeanCostRoll);
}

TEST(PairOrientationCost, MatchesTheCostVolumeOfThatPairAlone) {
  // Agreement between the scalar query and the vectorised volume (float arithmetic,
  // one view, no best-views selection).
  constexpr double kMaxDifference = 1e-3;
  Scene scene = MakeScene();
  // Part of view 2's mask cleared, so that the mask rule is compared as well.
  scene.pyramids[2].levels[0].mask(cv::Rect(0, 0, kWidth / 2, kHeight)).setTo(0);
  for (bool plane_jacobian : {true, false}) {
    for (int j = 1; j <= 3; ++j) {
      OrientationCostOptions options;
      options.adjacent_views = {j};
      options.views_kept = 1;
      options.truncation = 0.9;
      options.plane_jacobian = plane_jacobian;
      options.roll_compensation = false;  // the volume takes the roll at the middle label
      const MatchingCost cost =
          ComputeOrientationCost(scene.cameras, scene.pyramids, 0, scene.labels, options);
      const PairOrientationCost pair(scene.cameras[0], scene.pyramids[0], scene.cameras[j],
                                     scene.pyramids[j], options);
      int outside = 0, compared = 0;
      for (int y = 3; y < kHeight; y += 7) {
        for (int x = 2; x < kWidth; x += 9) {
          for (int k = 0; k < scene.labels.count; k += 3) {
            const std::optional<double> c = pair.Cost(Eigen::Vector2d(x, y), scene.labels.Depth(k));
            if (!c) ++outside;
            ++compared;
            ASSERT_NEAR(c.value_or(options.truncation), cost.volume.at(k, y, x), kMaxDifference)
                << "view " << j << " pixel " << x << "," << y << " label " << k;
            if (c) {
              ASSERT_GE(*c, 0.0);
              ASSERT_LE(*c, options.truncation);
            }
          }
        }
      }
      EXPECT_LT(outside, compared);
      if (j == 2) {
        EXPECT_GT(outside, compared / 10);  // the cleared half of its mask
      }
    }
  }
}

TEST(CameraRoll, TurningAboutTheOpticalAxisAddsTheAngle) {
  const std::vector<Camera> rig = PlaneRig(kWidth, kHeight, kFocal_px, 0.6, kBaseline_m);
  for (int j = 1; j < 4; ++j) {
    const double base = CameraRoll(rig[0], rig[j], 0.6);
    for (double angle : {-1.2, -0.4, 0.3, 0.9}) {
      double diff = CameraRoll(rig[0], RolledCamera(rig[j], angle), 0.6) - base - angle;
      diff = std::remainder(diff, M_PI);
      EXPECT_NEAR(diff, 0.0, kMaxRollError_rad) << "camera " << j << " angle " << angle;
    }
  }
  EXPECT_NEAR(CameraRoll(rig[0], rig[0], 0.6), 0.0, kMaxRollError_rad);
}

TEST(OpticalAxisAngle, IsTheAngleBetweenViewingDirections) {
  const std::vector<Camera> rig = PlaneRig(kWidth, kHeight, kFocal_px, 0.6, kBaseline_m);
  EXPECT_NEAR(OpticalAxisAngle(rig[0], rig[1]), std::atan2(kBaseline_m, 0.6), 1e-9);
  EXPECT_NEAR(OpticalAxisAngle(rig[0], rig[0]), 0.0, 1e-9);
}

TEST(OrientationCost, PixelsOutsideTheReferenceMaskAreInvalidWithZeroCost) {
  Scene scene = MakeScene();
  // Mask the reference: only the central rectangle is hair.
  cv::Mat mask = cv::Mat::zeros(kHeight, kWidth, CV_8U);
  mask(cv::Rect(50, 40, 100, 70)).setTo(255);
  const cv::Mat texture = StrandTexture(21);
  scene.pyramids[0] =
      ComputeOrientationPyramid(RenderPlane(scene.cameras[0], texture, scene.depth_m), mask, Bank(),
                                OrientationFieldOptions{});
  const MatchingCost cost =
      ComputeOrientationCost(scene.cameras, scene.pyramids, 0, scene.labels, {});
  EXPECT_EQ(cv::countNonZero(cost.valid), 100 * 70);
  for (int k = 0; k < cost.volume.num_labels(); k += 7) {
    EXPECT_EQ(cost.volume.at(k, 5, 5), 0.0f);
    EXPECT_EQ(cost.volume.at(k, 140, 190), 0.0f);
  }
  EXPECT_GT(ShareAtLabel(cost.volume, cost.valid, kTrueLabel, kLabelTolerance), kMinShareRaw);
}

TEST(OrientationCost, SamplesOutsideAdjacentMasksCostTheTruncation) {
  Scene scene = MakeScene();
  // Empty masks in every adjacent view: every sample is outside a mask.
  for (int j = 1; j < 4; ++j) {
    for (OrientationField& level : scene.pyramids[j].levels) level.mask.setTo(0);
  }
  OrientationCostOptions options;
  options.truncation = 0.8;
  const MatchingCost cost =
      ComputeOrientationCost(scene.cameras, scene.pyramids, 0, scene.labels, options);
  for (int k = 0; k < cost.volume.num_labels(); k += 5) {
    EXPECT_FLOAT_EQ(cost.volume.at(k, kHeight / 2, kWidth / 2), 0.8f);
  }
}

TEST(OrientationCost, RejectsMismatchedInputs) {
  const Scene scene = MakeScene();
  std::vector<OrientationPyramid> too_few(scene.pyramids.begin(), scene.pyramids.begin() + 3);
  EXPECT_THROW(ComputeOrientationCost(scene.cameras, too_few, 0, scene.labels, {}), MismatchError);
  OrientationCostOptions options;
  options.level_weights = {1, 1, 1, 1};  // the pyramids have 3 levels
  try {
    ComputeOrientationCost(scene.cameras, scene.pyramids, 0, scene.labels, options);
    FAIL();
  } catch (const MismatchError& e) {
    EXPECT_NE(std::string(e.what()).find("needs 4 levels"), std::string::npos) << e.what();
  }
  options = {};
  options.adjacent_views = {0};
  EXPECT_THROW(ComputeOrientationCost(scene.cameras, scene.pyramids, 0, scene.labels, options),
               MismatchError);
  EXPECT_THROW(ComputeOrientationCost(scene.cameras, scene.pyramids, 7, scene.labels, {}),
               MismatchError);
}

void ExpectOptionsError(const OrientationCostOptions& options, const std::string& field,
                        const std::string& value) {
  try {
    options.Validate();
    FAIL() << "expected OptionsError for " << field;
  } catch (const OptionsError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(field), std::string::npos) << message;
    EXPECT_NE(message.find(value), std::string::npos) << message;
  }
}

TEST(OrientationCostOptions, ValidateNamesFieldValueAndRule) {
  OrientationCostOptions o;
  EXPECT_NO_THROW(o.Validate());
  o.level_weights = {};
  ExpectOptionsError(o, "level_weights", "0");
  o = {};
  o.level_weights = {1, -1};
  ExpectOptionsError(o, "level_weights[1]", "-1");
  o = {};
  o.level_weights = {0, 0};
  ExpectOptionsError(o, "level_weights", "must sum");
  o = {};
  o.truncation = 3;
  ExpectOptionsError(o, "truncation", "3");
  o = {};
  o.axis_angle_sigma_rad = 0;
  ExpectOptionsError(o, "axis_angle_sigma_rad", "0");
  o = {};
  o.epipolar_eta = -0.5;
  ExpectOptionsError(o, "epipolar_eta", "-0.5");
  o = {};
  o.views_kept = 0;
  ExpectOptionsError(o, "views_kept", "0");
  o = {};
  o.num_threads = 100;
  ExpectOptionsError(o, "num_threads", "100");
}

}  // namespace
}  // namespace hair4d
