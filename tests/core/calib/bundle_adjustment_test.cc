#include "core/calib/bundle_adjustment.h"

#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <random>

#include "core/calib/extrinsics.h"
#include "core/calib/internal/reprojection_error.h"
#include "core/util/error.h"
#include "tests/core/calib/synthetic_board.h"

namespace hair4d::calib {
namespace {

using testing::MakeBoardPoses;
using testing::MakeTestRig;
using testing::ProjectCorners;

// The issue's targets for bundle adjustment on 0.2 px noise.
constexpr double kMaxPositionError_m = 1e-3;
constexpr double kMaxRotationError_deg = 0.1;
constexpr double kMaxRms_px = 0.3;
constexpr double kMaxFocalError_px = 2.0;
constexpr double kNoise_px = 0.2;
constexpr int kBoardPoses = 30;
// Initial errors: camera position, rotation, focal length, board pose.
constexpr double kPerturbPosition_m = 5e-3;
constexpr double kPerturbRotation_deg = 1.0;
constexpr double kPerturbFocal = 0.02;
constexpr double kPerturbBoardPosition_m = 3e-3;
constexpr double kPerturbBoardRotation_deg = 0.5;
// How far 2% gross outliers may move the robust solution.
constexpr double kMaxOutlierShift_m = 0.5e-3;
constexpr double kMaxOutlierShift_deg = 0.05;
// Autodiff vs numeric differentiation of the cost functor.
constexpr double kGradientCheckRelativePrecision = 1e-6;
constexpr double kResidualTolerance_px = 1e-9;

Eigen::Matrix3d SmallRotation(std::mt19937& rng, double angle_deg) {
  std::normal_distribution<double> normal(0.0, 1.0);
  const Eigen::Vector3d axis = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
  return Eigen::AngleAxisd(angle_deg * M_PI / 180.0, axis).toRotationMatrix();
}

Eigen::Vector3d SmallOffset(std::mt19937& rng, double length_m) {
  std::normal_distribution<double> normal(0.0, 1.0);
  return length_m * Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
}

struct SyntheticProblem {
  CalibrationBoard board;
  std::vector<Camera> truth;
  std::vector<Eigen::Isometry3d> true_boards;
  std::vector<BoardObservation> observations;
};

SyntheticProblem MakeProblem(unsigned seed) {
  SyntheticProblem p;
  p.truth = MakeTestRig();
  p.true_boards = MakeBoardPoses(p.board, kBoardPoses, seed);
  std::mt19937 rng(seed + 1);
  std::normal_distribution<double> noise(0.0, kNoise_px);
  for (int c = 0; c < static_cast<int>(p.truth.size()); ++c) {
    for (int b = 0; b < kBoardPoses; ++b) {
      BoardObservation obs{c, b, ProjectCorners(p.truth[c], p.board, p.true_boards[b])};
      for (Eigen::Vector2d& px : obs.corners_px) {
        EXPECT_TRUE(p.truth[c].InImage(px, 5.0)) << "camera " << c << " board " << b;
        px += Eigen::Vector2d(noise(rng), noise(rng));
      }
      p.observations.push_back(obs);
    }
  }
  return p;
}

TEST(BundleAdjustment, RecoversRigFromNoisyCornersWithinIssueTargets) {
  const SyntheticProblem p = MakeProblem(7);
  std::mt19937 rng(11);
  std::vector<Camera> cameras = p.truth;
  for (size_t c = 0; c < cameras.size(); ++c) {
    const double focal_scale = 1.0 + (c % 2 == 0 ? kPerturbFocal : -kPerturbFocal);
    cameras[c].fx *= focal_scale;
    cameras[c].fy *= focal_scale;
    if (c == 0) continue;  // the reference camera is the world frame
    const Eigen::Vector3d centre = cameras[c].Center() + SmallOffset(rng, kPerturbPosition_m);
    cameras[c].R = SmallRotation(rng, kPerturbRotation_deg) * cameras[c].R;
    cameras[c].t = -cameras[c].R * centre;
  }
  std::vector<Eigen::Isometry3d> boards = p.true_boards;
  for (Eigen::Isometry3d& b : boards) {
    b.linear() = SmallRotation(rng, kPerturbBoardRotation_deg) * b.linear();
    b.translation() += SmallOffset(rng, kPerturbBoardPosition_m);
  }

  BundleAdjustmentOptions options;
  const BundleAdjustmentSummary summary =
      AdjustBundle(options, p.board.CornersInBoard(), p.observations, &cameras, &boards);

  EXPECT_TRUE(summary.converged) << summary.termination;
  EXPECT_GT(summary.initial_rms_px, 5.0);
  EXPECT_LE(summary.final_rms_px, kMaxRms_px);
  ASSERT_EQ(summary.camera_rms_px.size(), 4u);
  for (size_t c = 0; c < cameras.size(); ++c) {
    const double position_error_m = (cameras[c].Center() - p.truth[c].Center()).norm();
    const double rotation_error_deg =
        RotationAngleBetween(cameras[c].R, p.truth[c].R) * 180.0 / M_PI;
    EXPECT_LE(position_error_m, kMaxPositionError_m) << cameras[c].name;
    EXPECT_LE(rotation_error_deg, kMaxRotationError_deg) << cameras[c].name;
    EXPECT_NEAR(cameras[c].fx, p.truth[c].fx, kMaxFocalError_px) << cameras[c].name;
    EXPECT_NEAR(cameras[c].fy, p.truth[c].fy, kMaxFocalError_px) << cameras[c].name;
    EXPECT_LE(summary.camera_rms_px[c], kMaxRms_px) << cameras[c].name;
    EXPECT_EQ(summary.camera_corners[c], kBoardPoses * p.board.CornerCount());
    std::printf("BA %s: position error %.3f mm, rotation error %.4f deg, rms %.3f px\n",
                cameras[c].name.c_str(), 1e3 * position_error_m, rotation_error_deg,
                summary.camera_rms_px[c]);
  }
  std::printf("BA: rms %.3f -> %.3f px in %d iterations\n", summary.initial_rms_px,
              summary.final_rms_px, summary.iterations);
  // The reference camera did not move.
  EXPECT_EQ(cameras[0].R, p.truth[0].R);
  EXPECT_EQ(cameras[0].t, p.truth[0].t);
}

TEST(BundleAdjustment, CauchyLossIgnoresGrossOutliers) {
  const SyntheticProblem clean = MakeProblem(21);
  SyntheticProblem p = clean;
  // Throw 2% of the corners 30 px away.
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> pick(0, 99);
  for (BoardObservation& obs : p.observations) {
    for (Eigen::Vector2d& px : obs.corners_px) {
      if (pick(rng) < 2) px += Eigen::Vector2d(30.0, -25.0);
    }
  }
  BundleAdjustmentOptions options;
  options.loss = RobustLoss::kCauchy;
  options.loss_scale_px = 1.0;
  std::vector<Camera> reference = clean.truth, robust = clean.truth;
  std::vector<Eigen::Isometry3d> reference_boards = clean.true_boards,
                                 robust_boards = clean.true_boards;
  AdjustBundle(options, clean.board.CornersInBoard(), clean.observations, &reference,
               &reference_boards);
  AdjustBundle(options, p.board.CornersInBoard(), p.observations, &robust, &robust_boards);
  // The outliers move the solution by a fraction of the noise-limited error.
  for (size_t c = 0; c < robust.size(); ++c) {
    EXPECT_LE((robust[c].Center() - reference[c].Center()).norm(), kMaxOutlierShift_m);
    EXPECT_LE(RotationAngleBetween(robust[c].R, reference[c].R) * 180.0 / M_PI,
              kMaxOutlierShift_deg);
  }
}

TEST(BundleAdjustment, RadialDistortionIsRecovered) {
  SyntheticProblem p;
  p.truth = MakeTestRig();
  for (Camera& c : p.truth) c.distortion = {-0.12, 0.05, 0, 0, 0};
  p.true_boards = MakeBoardPoses(p.board, kBoardPoses, 3);
  for (int c = 0; c < 4; ++c) {
    for (int b = 0; b < kBoardPoses; ++b) {
      p.observations.push_back({c, b, ProjectCorners(p.truth[c], p.board, p.true_boards[b])});
    }
  }
  std::vector<Camera> cameras = p.truth;
  for (Camera& c : cameras) c.distortion = {0, 0, 0, 0, 0};
  std::vector<Eigen::Isometry3d> boards = p.true_boards;
  BundleAdjustmentOptions options;
  options.distortion = DistortionModel::kRadial;
  const BundleAdjustmentSummary summary =
      AdjustBundle(options, p.board.CornersInBoard(), p.observations, &cameras, &boards);
  EXPECT_LE(summary.final_rms_px, 1e-3);
  for (const Camera& c : cameras) {
    EXPECT_NEAR(c.distortion[0], -0.12, 1e-3) << c.name;
    EXPECT_NEAR(c.distortion[1], 0.05, 5e-3) << c.name;
    EXPECT_EQ(c.distortion[2], 0.0);  // tangential and k3 held at zero
    EXPECT_EQ(c.distortion[3], 0.0);
    EXPECT_EQ(c.distortion[4], 0.0);
  }
}

// Parameter blocks of the cost functor at a non-trivial point.
struct FunctorPoint {
  double intrinsics[4] = {830.0, 825.0, 321.0, 238.0};
  double distortion[5] = {-0.1, 0.02, 0.001, -0.002, 0.01};
  double cam_from_world[6] = {0.1, -0.2, 0.05, 0.02, -0.01, 0.8};
  double world_from_board[6] = {0.3, 2.9, -0.1, 0.1, 0.05, 0.02};
};

TEST(BoardCornerReprojectionError, AutodiffJacobiansMatchNumericDifferentiation) {
  FunctorPoint p;
  std::unique_ptr<ceres::CostFunction> cost(internal::BoardCornerReprojectionError::Create(
      Eigen::Vector2d(300.0, 200.0), Eigen::Vector3d(0.075, 0.05, 0.0)));
  ceres::NumericDiffOptions numeric_options;
  ceres::GradientChecker checker(cost.get(),
                                 static_cast<const std::vector<const ceres::Manifold*>*>(nullptr),
                                 numeric_options);
  const double* parameters[] = {p.intrinsics, p.distortion, p.cam_from_world, p.world_from_board};
  ceres::GradientChecker::ProbeResults results;
  EXPECT_TRUE(checker.Probe(parameters, kGradientCheckRelativePrecision, &results))
      << results.error_log;
  EXPECT_LE(results.maximum_relative_error, kGradientCheckRelativePrecision);
}

TEST(BoardCornerReprojectionError, ResidualMatchesCameraProjection) {
  FunctorPoint p;
  const Eigen::Vector3d corner(0.075, 0.05, 0.0);
  const Eigen::Vector2d observed(300.0, 200.0);
  internal::BoardCornerReprojectionError functor(observed, corner);
  double residual[2];
  ASSERT_TRUE(functor(p.intrinsics, p.distortion, p.cam_from_world, p.world_from_board, residual));

  auto pose = [](const double* v) {
    const Eigen::Vector3d aa(v[0], v[1], v[2]);
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = Eigen::AngleAxisd(aa.norm(), aa.normalized()).toRotationMatrix();
    t.translation() = Eigen::Vector3d(v[3], v[4], v[5]);
    return t;
  };
  Camera camera;
  camera.fx = p.intrinsics[0];
  camera.fy = p.intrinsics[1];
  camera.cx = p.intrinsics[2];
  camera.cy = p.intrinsics[3];
  for (int i = 0; i < 5; ++i) camera.distortion[i] = p.distortion[i];
  const Eigen::Isometry3d cam_from_world = pose(p.cam_from_world);
  camera.R = cam_from_world.linear();
  camera.t = cam_from_world.translation();
  const Eigen::Vector2d expected =
      camera.ProjectCam(camera.CamFromWorld(pose(p.world_from_board) * corner)) - observed;
  EXPECT_NEAR(residual[0], expected.x(), kResidualTolerance_px);
  EXPECT_NEAR(residual[1], expected.y(), kResidualTolerance_px);
}

TEST(BundleAdjustmentOptions, ValidateNamesFieldValueAndRule) {
  auto message = [](const BundleAdjustmentOptions& o) {
    try {
      o.Validate();
    } catch (const OptionsError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  BundleAdjustmentOptions o;
  EXPECT_EQ(message(o), "no error");
  o.loss_scale_px = 0.0;
  EXPECT_EQ(message(o), "bundle_adjustment.loss_scale_px: 0.000000 px; must be a finite value > 0");
  o = {};
  o.max_iterations = 0;
  EXPECT_EQ(message(o), "bundle_adjustment.max_iterations: 0; must be at least 1");
  o = {};
  o.function_tolerance = 1.5;
  EXPECT_EQ(message(o), "bundle_adjustment.function_tolerance: 1.500000; must be in (0, 1)");
  o = {};
  o.parameter_tolerance = 0.0;
  EXPECT_EQ(message(o), "bundle_adjustment.parameter_tolerance: 0.000000; must be in (0, 1)");
  o = {};
  o.reference_camera = -1;
  EXPECT_EQ(message(o), "bundle_adjustment.reference_camera: -1; must be a camera index >= 0");
  o = {};
  o.num_threads = 0;
  EXPECT_EQ(message(o), "bundle_adjustment.num_threads: 0; must be at least 1");
}

TEST(BundleAdjustment, ReferenceCameraOutOfRangeIsAnOptionsError) {
  SyntheticProblem p = MakeProblem(2);
  BundleAdjustmentOptions options;
  options.reference_camera = 4;
  EXPECT_THROW(
      AdjustBundle(options, p.board.CornersInBoard(), p.observations, &p.truth, &p.true_boards),
      OptionsError);
}

}  // namespace
}  // namespace hair4d::calib
