// Scores an estimated head pose track against the synthetic truth (docs/FORMATS.md,
// eval.json "head_pose"). Poses are world_from_head (X_world = R X_head + t), metres in;
// millimetres and degrees out. Compute only; no file I/O.
//
// The tracker's head frame is its own (a proxy fitted to the images), not the synthetic
// head frame, so motions are compared, relative to the first frame f0 with an estimate:
//   rotation error  the angle of ΔR_est ΔR_trueᵀ, with ΔR = R(t) R(f0)ᵀ;
//   position error  |ΔT_est(c0) − c_true(t)|, where c0 = t_true(f0) is the true head centre
//                   at f0, ΔT_est(p) = R_est(t) R_est(f0)ᵀ (p − t_est(f0)) + t_est(t) moves
//                   a point by the estimated motion since f0, and c_true(t) = t_true(t).
// An estimate that differs from the truth by a constant change of head frame
// (E(t) = T(t) X for a fixed X) scores zero on both.
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <vector>

namespace hair4d {

struct HeadPoseSample {
  int frame = 0;
  Eigen::Isometry3d truth = Eigen::Isometry3d::Identity();  // world_from_head, synthetic head
  std::optional<Eigen::Isometry3d> estimate;                // world_from_head, tracker's head
};

struct HeadPoseFrameError {
  int frame = 0;
  double rotation_error_deg = 0.0;
  double position_error_mm = 0.0;
  double true_rotation_deg = 0.0;  // the true head rotation since f0
};

struct HeadPoseScores {
  std::optional<int> reference_frame;      // f0; none when no frame has an estimate
  std::vector<HeadPoseFrameError> frames;  // the frames with an estimate, in input order
  int frames_with_pose = 0;
  int frames_without_pose = 0;
  // Over `frames` (NaN when empty); quantiles by the nearest rank (core/util/statistics.h).
  double rotation_error_median_deg = 0.0, rotation_error_p90_deg = 0.0,
         rotation_error_max_deg = 0.0;
  double position_error_median_mm = 0.0, position_error_p90_mm = 0.0, position_error_max_mm = 0.0;
  double true_rotation_median_deg = 0.0;  // median true rotation from f0, for context
};

// The angle of a rotation matrix, degrees in [0, 180].
double RotationAngleDeg(const Eigen::Matrix3d& rotation);

// Scores `samples` (in frame order); f0 is the first sample with an estimate.
HeadPoseScores ScoreHeadPoses(const std::vector<HeadPoseSample>& samples);

}  // namespace hair4d
