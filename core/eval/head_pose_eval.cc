#include "core/eval/head_pose_eval.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/util/statistics.h"

namespace hair4d {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

double Max(const std::vector<double>& values) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  return *std::max_element(values.begin(), values.end());
}

}  // namespace

double RotationAngleDeg(const Eigen::Matrix3d& r) {
  // atan2 of |axis·sin| and cos is accurate at small angles, where acos of the trace is not.
  const Eigen::Vector3d s(r(2, 1) - r(1, 2), r(0, 2) - r(2, 0), r(1, 0) - r(0, 1));
  const double cos_angle = 0.5 * (r.trace() - 1.0);
  return std::atan2(0.5 * s.norm(), cos_angle) * kRadToDeg;
}

HeadPoseScores ScoreHeadPoses(const std::vector<HeadPoseSample>& samples) {
  HeadPoseScores scores;
  const HeadPoseSample* first = nullptr;
  for (const HeadPoseSample& s : samples) {
    if (!s.estimate) {
      ++scores.frames_without_pose;
      continue;
    }
    ++scores.frames_with_pose;
    if (!first) {
      first = &s;
      scores.reference_frame = s.frame;
    }
    const Eigen::Matrix3d d_est = s.estimate->linear() * first->estimate->linear().transpose();
    const Eigen::Matrix3d d_true = s.truth.linear() * first->truth.linear().transpose();
    const Eigen::Vector3d c0 = first->truth.translation();
    const Eigen::Vector3d moved =
        d_est * (c0 - first->estimate->translation()) + s.estimate->translation();
    HeadPoseFrameError e;
    e.frame = s.frame;
    e.rotation_error_deg = RotationAngleDeg(d_est * d_true.transpose());
    e.position_error_mm = (moved - s.truth.translation()).norm() * 1e3;
    e.true_rotation_deg = RotationAngleDeg(d_true);
    scores.frames.push_back(e);
  }
  std::vector<double> rotation, position, motion;
  for (const HeadPoseFrameError& e : scores.frames) {
    rotation.push_back(e.rotation_error_deg);
    position.push_back(e.position_error_mm);
    motion.push_back(e.true_rotation_deg);
  }
  scores.rotation_error_max_deg = Max(rotation);
  scores.position_error_max_mm = Max(position);
  scores.rotation_error_median_deg = Quantile(rotation, 0.5);
  scores.rotation_error_p90_deg = Quantile(rotation, 0.9);
  scores.position_error_median_mm = Quantile(position, 0.5);
  scores.position_error_p90_mm = Quantile(position, 0.9);
  scores.true_rotation_median_deg = Quantile(motion, 0.5);
  return scores;
}

}  // namespace hair4d
