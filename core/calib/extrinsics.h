// Initial rig extrinsics from per-camera board poses: the reference camera is
// the world; every other camera is linked to it through a spanning tree whose
// edges are the camera pairs that see the board in the most common frames.
// Each edge's relative pose is a robust average over those frames; board poses
// in the world are then averaged over the cameras that see them.
//
// Poses are Eigen::Isometry3d named target_from_source (X_target = T * X_source),
// metres. Rotation averaging: the chordal L2 mean of unit quaternions
// (F. L. Markley et al., "Averaging quaternions", JGCD 2007), recomputed over
// the samples within a multiple of the median angular deviation.
#pragma once

#include <Eigen/Geometry>
#include <map>
#include <string>
#include <vector>

#include "core/geometry/camera.h"

namespace hair4d::calib {

struct RotationAverage {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  std::vector<bool> inlier;         // per sample
  double median_deviation_rad = 0;  // of all samples from the final mean
};

// Robust mean of `rotations` (at least one). Samples further than
// max(outlier_factor * median deviation, min_outlier_angle_rad) from the
// chordal mean are left out of the final mean.
RotationAverage AverageRotations(const std::vector<Eigen::Matrix3d>& rotations,
                                 double outlier_factor = 3.0,
                                 double min_outlier_angle_rad = 0.5 * M_PI / 180.0);

// Angle of the rotation a^T b, radians.
double RotationAngleBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

struct ExtrinsicsOptions {
  int reference_camera = 0;   // index of the camera that is the world frame
  int min_shared_frames = 2;  // frames two cameras must both see the board in to be linked, >= 1

  void Validate() const;  // OptionsError naming field, value, rule
};

// One edge of the spanning tree.
struct CameraLink {
  int parent = 0;                  // camera already linked to the reference
  int child = 0;                   // camera linked through it
  int shared_frames = 0;           // frames both see the board in
  int inlier_frames = 0;           // frames kept by the rotation average
  double rotation_spread_deg = 0;  // median deviation of the per-frame relative rotations
};

struct RigInitialization {
  std::vector<Eigen::Isometry3d> cam_from_world;      // per camera; the reference is identity
  std::map<int, Eigen::Isometry3d> world_from_board;  // per frame seen by any camera
  std::vector<CameraLink> links;                      // in the order cameras were linked
};

// `cam_from_board[c]` holds camera c's board poses by frame; `sources[c]`
// names the camera in messages. Throws CalibrationError naming a camera that
// cannot be linked (no frames shared with the linked cameras, or fewer than
// min_shared_frames). No I/O.
RigInitialization InitializeRig(const std::vector<std::map<int, Eigen::Isometry3d>>& cam_from_board,
                                const std::vector<std::string>& sources,
                                const ExtrinsicsOptions& options);

}  // namespace hair4d::calib
