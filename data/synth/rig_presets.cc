#include "data/synth/rig_presets.h"

#include <cmath>

#include "core/util/error.h"

namespace hair4d::synth {
namespace {

struct CameraPlacement {
  double yaw_deg;        // about world y; 0 = in front of the face (+z)
  double elevation_deg;  // above the horizontal plane through the target
  double distance_m;
};

constexpr double kDegToRad = M_PI / 180.0;

// Placements of the front rig (yaw positive toward +x, the head's left).
constexpr CameraPlacement kFrontPlacements[] = {
    {-20.0, 0.0, 0.85},
    {20.0, 0.0, 0.85},
    {0.0, 30.0, 0.78},
    {8.0, -18.0, 0.92},
};

}  // namespace

std::string RigPresetName(RigPreset preset) {
  switch (preset) {
    case RigPreset::kFront:
      return "front";
    case RigPreset::kBack:
      return "back";
    case RigPreset::kCheckerboard:
      return "checkerboard";
  }
  return "unknown";
}

Rig MakeRig(RigPreset preset, int width, int height) {
  if (width < 16 || width > 8192)
    throw OptionsError("width", std::to_string(width) + " is outside [16, 8192] pixels");
  if (height < 16 || height > 8192)
    throw OptionsError("height", std::to_string(height) + " is outside [16, 8192] pixels");
  Rig rig;
  rig.frame_rate_hz = kSynthFrameRate_hz;
  const double focal_px = kFocalPerWidth * width;
  const bool back = preset == RigPreset::kBack;
  // The back rig looks a little lower: that is where the hair falls.
  const Eigen::Vector3d target =
      back ? Eigen::Vector3d(0.0, -0.06, 0.0) : Eigen::Vector3d(0.0, 0.0, 0.0);
  int index = 0;
  for (const CameraPlacement& place : kFrontPlacements) {
    const double yaw = (place.yaw_deg + (back ? 180.0 : 0.0)) * kDegToRad;
    const double elev = place.elevation_deg * kDegToRad;
    const Eigen::Vector3d dir(std::sin(yaw) * std::cos(elev), std::sin(elev),
                              std::cos(yaw) * std::cos(elev));
    const Eigen::Vector3d eye = target + place.distance_m * dir;
    rig.cameras.push_back(LookAtCamera("cam" + std::to_string(index), width, height, focal_px, eye,
                                       target, Eigen::Vector3d::UnitY()));
    ++index;
  }
  return rig;
}

std::vector<Eigen::Vector3d> Checkerboard::CornersInBoard() const {
  std::vector<Eigen::Vector3d> corners;
  corners.reserve(static_cast<size_t>(inner_cols) * inner_rows);
  for (int r = 0; r < inner_rows; ++r) {
    for (int c = 0; c < inner_cols; ++c) corners.emplace_back(c * square_m, r * square_m, 0.0);
  }
  return corners;
}

Eigen::Isometry3d BoardPoseAt(const Checkerboard& board, double t) {
  // Frontal: board x -> world x, board y -> world -y, board z -> world -z.
  Eigen::Matrix3d frontal;
  frontal << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  const double tilt_x = 32.0 * kDegToRad * std::sin(2.0 * M_PI * 0.9 * t + 0.3);
  const double tilt_y = 35.0 * kDegToRad * std::sin(2.0 * M_PI * 1.3 * t + 1.1);
  const double roll = 20.0 * kDegToRad * std::sin(2.0 * M_PI * 0.7 * t + 2.0);
  const Eigen::Matrix3d r = (Eigen::AngleAxisd(tilt_y, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(tilt_x, Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()))
                                .toRotationMatrix() *
                            frontal;
  const Eigen::Vector3d centre_world(0.04 * std::sin(2.0 * M_PI * 1.1 * t),
                                     0.03 * std::sin(2.0 * M_PI * 0.8 * t + 0.5),
                                     0.05 * std::sin(2.0 * M_PI * 0.6 * t + 1.7));
  Eigen::Isometry3d world_from_board = Eigen::Isometry3d::Identity();
  world_from_board.linear() = r;
  world_from_board.translation() = centre_world - r * board.Centre();
  return world_from_board;
}

}  // namespace hair4d::synth
