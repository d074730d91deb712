#include "core/calib/corner_detection.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "core/util/error.h"
#include "tests/core/calib/synthetic_board.h"

namespace hair4d::calib {
namespace {

using testing::MakeBoardPoses;
using testing::MakeTestRig;
using testing::ProjectCorners;
using testing::RenderBoard;

// The target: every corner within 0.2 px of its true projection.
constexpr double kMaxCornerError_px = 0.2;

double MaxCornerError(const std::vector<Eigen::Vector2d>& found,
                      const std::vector<Eigen::Vector2d>& truth) {
  double worst = 0;
  for (size_t i = 0; i < truth.size(); ++i) worst = std::max(worst, (found[i] - truth[i]).norm());
  return worst;
}

TEST(DetectBoardCorners, FindsEveryCornerOfRenderedBoardsWithinTarget) {
  const CalibrationBoard board;
  const std::vector<Camera> rig = MakeTestRig();
  const std::vector<Eigen::Isometry3d> poses = MakeBoardPoses(board, 4, 17);
  double worst = 0;
  for (const Camera& camera : rig) {
    for (size_t i = 0; i < poses.size(); ++i) {
      const cv::Mat image = RenderBoard(camera, board, poses[i]);
      const auto corners = DetectBoardCorners(image, board, CornerDetectionOptions());
      ASSERT_TRUE(corners.has_value()) << camera.name << " pose " << i;
      ASSERT_EQ(corners->size(), 54u);
      const double error = MaxCornerError(*corners, ProjectCorners(camera, board, poses[i]));
      EXPECT_LE(error, kMaxCornerError_px) << camera.name << " pose " << i;
      worst = std::max(worst, error);
    }
  }
  std::printf("corner detection: worst corner error %.3f px\n", worst);
}

TEST(DetectBoardCorners, ClassicDetectorWithCornerSubPixAlsoMeetsTarget) {
  const CalibrationBoard board;
  const Camera camera = MakeTestRig()[2];
  CornerDetectionOptions options;
  options.sector_based = false;
  for (const Eigen::Isometry3d& pose : MakeBoardPoses(board, 3, 5)) {
    const auto corners = DetectBoardCorners(RenderBoard(camera, board, pose), board, options);
    ASSERT_TRUE(corners.has_value());
    EXPECT_LE(MaxCornerError(*corners, ProjectCorners(camera, board, pose)), kMaxCornerError_px);
  }
}

TEST(DetectBoardCorners, KeepsBoardOrderWhenTheBoardIsUpsideDownOrInColour) {
  const CalibrationBoard board;
  const Camera camera = MakeTestRig()[0];
  Eigen::Isometry3d pose = MakeBoardPoses(board, 1, 3)[0];
  // Half a turn about the board's normal, through its centre.
  Eigen::Isometry3d half_turn = Eigen::Isometry3d::Identity();
  half_turn.translate(board.Centre());
  half_turn.rotate(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()));
  half_turn.translate(-board.Centre());
  for (const Eigen::Isometry3d& p : {pose, Eigen::Isometry3d(pose * half_turn)}) {
    cv::Mat gray = RenderBoard(camera, board, p), colour;
    cv::cvtColor(gray, colour, cv::COLOR_GRAY2BGR);
    const auto corners = DetectBoardCorners(colour, board, CornerDetectionOptions());
    ASSERT_TRUE(corners.has_value());
    EXPECT_LE(MaxCornerError(*corners, ProjectCorners(camera, board, p)), kMaxCornerError_px);
  }
}

TEST(DetectBoardCorners, NoBoardOrPartlyHiddenBoardIsNotFound) {
  const CalibrationBoard board;
  const Camera camera = MakeTestRig()[1];
  const cv::Mat blank(camera.height, camera.width, CV_8UC1, cv::Scalar(110));
  EXPECT_FALSE(DetectBoardCorners(blank, board, CornerDetectionOptions()).has_value());
  cv::Mat hidden = RenderBoard(camera, board, MakeBoardPoses(board, 1, 9)[0]);
  hidden(cv::Rect(0, 0, camera.width / 2, camera.height)).setTo(110);
  EXPECT_FALSE(DetectBoardCorners(hidden, board, CornerDetectionOptions()).has_value());
  // A board of another size is not taken for this one.
  CalibrationBoard other;
  other.inner_cols = 7;
  other.inner_rows = 4;
  const cv::Mat image = RenderBoard(camera, other, MakeBoardPoses(other, 1, 4)[0]);
  EXPECT_FALSE(DetectBoardCorners(image, board, CornerDetectionOptions()).has_value());
}

TEST(CornerDetectionOptions, ValidateNamesFieldValueAndRule) {
  CornerDetectionOptions o;
  o.subpix_half_window_px = 1;
  try {
    o.Validate();
    FAIL() << "no error";
  } catch (const OptionsError& e) {
    EXPECT_STREQ(e.what(), "corner_detection.subpix_half_window_px: 1 px; must be in [2, 30]");
  }
  o = {};
  o.min_contrast = 0.0;
  try {
    o.Validate();
    FAIL() << "no error";
  } catch (const OptionsError& e) {
    EXPECT_STREQ(e.what(),
                 "corner_detection.min_contrast: 0.000000 grey levels; must be in [1, 255]");
  }
}

TEST(CalibrationBoard, ValidateRejectsSymmetricBoardsAndBadSizes) {
  auto message = [](const CalibrationBoard& b) {
    try {
      b.Validate();
    } catch (const OptionsError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CalibrationBoard b;
  EXPECT_EQ(message(b), "no error");
  b.inner_cols = 8;
  EXPECT_EQ(message(b),
            "board.inner_cols/inner_rows: 8x6 inner corners; one count must be even and the "
            "other odd, or the board looks the same after a half turn");
  b = {};
  b.inner_rows = 2;
  EXPECT_EQ(message(b), "board.inner_rows: 2 inner corners; must be at least 3");
  b = {};
  b.inner_cols = 1;
  EXPECT_EQ(message(b), "board.inner_cols: 1 inner corners; must be at least 3");
  b = {};
  b.square_m = -0.01;
  EXPECT_EQ(message(b), "board.square_m: -0.010000 m; must be a finite length > 0");
}

TEST(CalibrationBoard, CornersRunAlongRowsFromTheOrigin) {
  const CalibrationBoard b;
  const std::vector<Eigen::Vector3d> corners = b.CornersInBoard();
  ASSERT_EQ(corners.size(), 54u);
  EXPECT_EQ(corners[0], Eigen::Vector3d(0, 0, 0));
  EXPECT_EQ(corners[1], Eigen::Vector3d(0.025, 0, 0));
  EXPECT_EQ(corners[9], Eigen::Vector3d(0, 0.025, 0));
  EXPECT_NEAR(corners[53].x(), 8 * 0.025, 1e-15);
  EXPECT_NEAR(corners[53].y(), 5 * 0.025, 1e-15);
}

}  // namespace
}  // namespace hair4d::calib
