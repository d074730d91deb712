// Camera rigs of the synthetic captures and the calibration checkerboard.
//
// World frame = head frame at rest (data/synth/head.h): metres, y up, the face
// looks along +z. Cameras follow OpenCV conventions (core/geometry/camera.h),
// have no distortion, and are named cam0..cam3. The focal length is
// kFocalPerWidth * width, so --width/--height scale the image, not the view.
//
//   front: cam0 20 deg to the head's right, cam1 20 deg to its left (both level),
//          cam2 above (30 deg elevation), cam3 below and to the side
//          (-18 deg elevation, 8 deg yaw); 0.75-0.95 m from the head, all
//          converging on it, so baselines are horizontal, vertical and diagonal.
//   back:  the same rig turned 180 deg about the vertical axis (behind the head).
//   checkerboard: the front rig; the scene is a moving checkerboard.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "core/geometry/rig.h"

namespace hair4d::synth {

enum class RigPreset { kFront, kBack, kCheckerboard };

std::string RigPresetName(RigPreset preset);

constexpr double kFocalPerWidth = 1.3;  // focal length in pixels per image-width pixel
constexpr double kSynthFrameRate_hz = 100.0;

// The rig for `preset` at `width` x `height` pixels (each in [16, 8192]).
// Throws OptionsError on bad sizes.
Rig MakeRig(RigPreset preset, int width, int height);

// Planar checkerboard: `inner_cols` x `inner_rows` inner corners, squares of
// `square_m`. Board frame: origin at the first inner corner, x along a row of
// corners, y along a column, z = 0 is the printed plane; the printed side is
// seen from the board's -z side (world_from_board maps board -z toward the
// cameras), so that corner x and y run like image x and y in a frontal view.
// Corner (c, r) is at (c * square_m, r * square_m, 0) and has index r * inner_cols + c.
// The printed area is the (inner_cols + 1) x (inner_rows + 1) squares plus a
// white margin of one square; square (-1, -1) (top-left) is black.
struct Checkerboard {
  int inner_cols = 9;
  int inner_rows = 6;
  double square_m = 0.025;

  std::vector<Eigen::Vector3d> CornersInBoard() const;
  // Centre of the corner grid, board frame.
  Eigen::Vector3d Centre() const {
    return {0.5 * (inner_cols - 1) * square_m, 0.5 * (inner_rows - 1) * square_m, 0.0};
  }
};

// Smooth board motion for calibration: the board centre wanders within a few cm
// of the head position and the board tilts up to ~35 deg, facing the front rig
// (board +z toward world +z), in a path that shows many poses in 50 frames.
Eigen::Isometry3d BoardPoseAt(const Checkerboard& board, double time_s);

}  // namespace hair4d::synth
