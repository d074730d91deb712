// Test fixtures for core/calib: a 4-camera rig, board poses in front of it,
// and checkerboard images rendered through a camera (warpPerspective of a
// supersampled board texture, then a slight blur). World frame: y up; the
// cameras stand on the -z side, 0.7-1.0 m from the origin, looking at it.
#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <vector>

#include "core/calib/calibration_board.h"
#include "core/geometry/camera.h"

namespace hair4d::calib::testing {

constexpr int kImageWidth = 640;
constexpr int kImageHeight = 480;
constexpr double kFocal_px = 830.0;

// cam0 right, cam1 left, cam2 above, cam3 below and to the side.
std::vector<Camera> MakeTestRig();

// `count` board poses (world_from_board) near the origin, the printed side
// toward the cameras, tilted up to `max_tilt_deg`, from a fixed seed.
std::vector<Eigen::Isometry3d> MakeBoardPoses(const CalibrationBoard& board, int count,
                                              unsigned seed, double max_tilt_deg = 35.0);

// Grey image of `board` at `world_from_board` seen by `camera` (no distortion):
// black squares 30, white 220, background 110, Gaussian blur of `blur_sigma_px`.
cv::Mat RenderBoard(const Camera& camera, const CalibrationBoard& board,
                    const Eigen::Isometry3d& world_from_board, double blur_sigma_px = 0.6);

// Pixel of every board corner in `camera`.
std::vector<Eigen::Vector2d> ProjectCorners(const Camera& camera, const CalibrationBoard& board,
                                            const Eigen::Isometry3d& world_from_board);

}  // namespace hair4d::calib::testing
