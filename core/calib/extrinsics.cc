#include "core/calib/extrinsics.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cassert>
#include <cmath>

#include "core/calib/calibration_error.h"
#include "core/util/error.h"
#include "core/util/statistics.h"

namespace hair4d::calib {
namespace {

Eigen::Matrix3d ChordalMean(const std::vector<Eigen::Matrix3d>& rotations,
                            const std::vector<bool>& use) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  for (size_t i = 0; i < rotations.size(); ++i) {
    if (!use[i]) continue;
    const Eigen::Vector4d q = Eigen::Quaterniond(rotations[i]).normalized().coeffs();
    m += q * q.transpose();  // sign of q does not matter
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> solver(m);
  const Eigen::Vector4d q = solver.eigenvectors().col(3);  // largest eigenvalue
  // Eigen's coeffs() order is x, y, z, w.
  return Eigen::Quaterniond(q(3), q(0), q(1), q(2)).normalized().toRotationMatrix();
}

// The median, the mean of the two middle values for even n.
double Median(std::vector<double> values) {
  assert(!values.empty());
  return Quantile(values, 0.5, QuantileRule::kMidpoint);
}

// Robust mean pose of `poses` (rotation average, then the per-axis median of
// the translations of the rotation inliers).
Eigen::Isometry3d AveragePoses(const std::vector<Eigen::Isometry3d>& poses,
                               RotationAverage* average_out) {
  std::vector<Eigen::Matrix3d> rotations;
  for (const Eigen::Isometry3d& p : poses) rotations.push_back(p.linear());
  RotationAverage average = AverageRotations(rotations);
  Eigen::Vector3d translation;
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<double> values;
    for (size_t i = 0; i < poses.size(); ++i) {
      if (average.inlier[i]) values.push_back(poses[i].translation()(axis));
    }
    translation(axis) = Median(values);
  }
  Eigen::Isometry3d mean = Eigen::Isometry3d::Identity();
  mean.linear() = average.rotation;
  mean.translation() = translation;
  if (average_out) *average_out = std::move(average);
  return mean;
}

}  // namespace

double RotationAngleBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

RotationAverage AverageRotations(const std::vector<Eigen::Matrix3d>& rotations,
                                 double outlier_factor, double min_outlier_angle_rad) {
  assert(!rotations.empty());
  RotationAverage result;
  result.inlier.assign(rotations.size(), true);
  result.rotation = ChordalMean(rotations, result.inlier);
  for (int round = 0; round < 3; ++round) {
    std::vector<double> deviation;
    for (const Eigen::Matrix3d& r : rotations) {
      deviation.push_back(RotationAngleBetween(result.rotation, r));
    }
    result.median_deviation_rad = Median(deviation);
    const double limit =
        std::max(outlier_factor * result.median_deviation_rad, min_outlier_angle_rad);
    std::vector<bool> inlier(rotations.size());
    for (size_t i = 0; i < rotations.size(); ++i) inlier[i] = deviation[i] <= limit;
    if (inlier == result.inlier && round > 0) break;
    result.inlier = inlier;
    result.rotation = ChordalMean(rotations, result.inlier);
  }
  return result;
}

void ExtrinsicsOptions::Validate() const {
  if (reference_camera < 0) {
    throw OptionsError("extrinsics.reference_camera",
                       std::to_string(reference_camera) + "; must be a camera index >= 0");
  }
  if (min_shared_frames < 1) {
    throw OptionsError("extrinsics.min_shared_frames",
                       std::to_string(min_shared_frames) + " frames; must be at least 1");
  }
}

RigInitialization InitializeRig(const std::vector<std::map<int, Eigen::Isometry3d>>& cam_from_board,
                                const std::vector<std::string>& sources,
                                const ExtrinsicsOptions& options) {
  options.Validate();
  const int n = static_cast<int>(cam_from_board.size());
  assert(static_cast<int>(sources.size()) == n);
  if (options.reference_camera >= n) {
    throw OptionsError("extrinsics.reference_camera", std::to_string(options.reference_camera) +
                                                          "; the rig has " + std::to_string(n) +
                                                          " cameras");
  }
  auto shared_frames = [&](int a, int b) {
    std::vector<int> frames;
    for (const auto& [frame, pose] : cam_from_board[a]) {
      if (cam_from_board[b].count(frame)) frames.push_back(frame);
    }
    return frames;
  };

  RigInitialization init;
  init.cam_from_world.assign(n, Eigen::Isometry3d::Identity());
  std::vector<bool> linked(n, false);
  linked[options.reference_camera] = true;
  // Prim's algorithm on the number of shared frames (maximum spanning tree).
  for (int step = 1; step < n; ++step) {
    int best_parent = -1, best_child = -1;
    size_t best_count = 0;
    for (int a = 0; a < n; ++a) {
      if (!linked[a]) continue;
      for (int b = 0; b < n; ++b) {
        if (linked[b]) continue;
        const size_t count = shared_frames(a, b).size();
        if (count > best_count) {
          best_count = count;
          best_parent = a;
          best_child = b;
        }
      }
    }
    if (best_count < static_cast<size_t>(options.min_shared_frames)) {
      // Name the best candidate, or else the first camera that cannot be linked.
      int unlinked = best_child;
      for (int b = 0; b < n && unlinked < 0; ++b) {
        if (!linked[b]) unlinked = b;
      }
      throw CalibrationError(sources[unlinked],
                             "sees the board in at most " + std::to_string(best_count) +
                                 " frames together with a camera already linked to the reference " +
                                 sources[options.reference_camera] + "; linking needs at least " +
                                 std::to_string(options.min_shared_frames) + " shared frames");
    }
    const std::vector<int> frames = shared_frames(best_parent, best_child);
    // child_from_parent = child_from_board * board_from_parent, per shared frame.
    std::vector<Eigen::Isometry3d> relative;
    for (int frame : frames) {
      relative.push_back(cam_from_board[best_child].at(frame) *
                         cam_from_board[best_parent].at(frame).inverse());
    }
    RotationAverage average;
    const Eigen::Isometry3d child_from_parent = AveragePoses(relative, &average);
    init.cam_from_world[best_child] = child_from_parent * init.cam_from_world[best_parent];
    linked[best_child] = true;
    CameraLink link;
    link.parent = best_parent;
    link.child = best_child;
    link.shared_frames = static_cast<int>(frames.size());
    link.inlier_frames =
        static_cast<int>(std::count(average.inlier.begin(), average.inlier.end(), true));
    link.rotation_spread_deg = average.median_deviation_rad * 180.0 / M_PI;
    init.links.push_back(link);
  }

  // world_from_board = world_from_cam * cam_from_board, averaged over cameras.
  std::map<int, std::vector<Eigen::Isometry3d>> per_frame;
  for (int c = 0; c < n; ++c) {
    const Eigen::Isometry3d world_from_cam = init.cam_from_world[c].inverse();
    for (const auto& [frame, pose] : cam_from_board[c]) {
      per_frame[frame].push_back(world_from_cam * pose);
    }
  }
  for (const auto& [frame, poses] : per_frame) {
    init.world_from_board[frame] = AveragePoses(poses, nullptr);
  }
  return init;
}

}  // namespace hair4d::calib
