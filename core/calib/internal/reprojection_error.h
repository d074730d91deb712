// Internal to core/calib and its tests (includes Ceres): the reprojection error
// of one board corner, the residual of bundle_adjustment.cc.
//
// Parameter blocks:
//   intrinsics[4]       fx, fy, cx, cy, pixels
//   distortion[5]       k1, k2, p1, p2, k3 (OpenCV model, normalised coordinates)
//   cam_from_world[6]   angle-axis rotation (radians), then translation (metres)
//   world_from_board[6] angle-axis rotation, then translation
// Residual[2]: projected minus observed pixel, OpenCV pixel convention, the same
// projection as Camera::ProjectCam. Angle-axis avoids Ceres' w,x,y,z quaternion
// order altogether.
#pragma once

#include <ceres/autodiff_cost_function.h>
#include <ceres/rotation.h>

#include <Eigen/Core>

namespace hair4d::calib::internal {

struct BoardCornerReprojectionError {
  BoardCornerReprojectionError(const Eigen::Vector2d& observed_px,
                               const Eigen::Vector3d& corner_in_board)
      : observed_px_(observed_px), corner_in_board_(corner_in_board) {}

  template <typename T>
  bool operator()(const T* intrinsics, const T* distortion, const T* cam_from_world,
                  const T* world_from_board, T* residuals) const {
    const T corner[3] = {T(corner_in_board_.x()), T(corner_in_board_.y()), T(corner_in_board_.z())};
    T in_world[3];
    ceres::AngleAxisRotatePoint(world_from_board, corner, in_world);
    for (int i = 0; i < 3; ++i) in_world[i] += world_from_board[3 + i];
    T in_cam[3];
    ceres::AngleAxisRotatePoint(cam_from_world, in_world, in_cam);
    for (int i = 0; i < 3; ++i) in_cam[i] += cam_from_world[3 + i];

    const T x = in_cam[0] / in_cam[2];
    const T y = in_cam[1] / in_cam[2];
    const T& k1 = distortion[0];
    const T& k2 = distortion[1];
    const T& p1 = distortion[2];
    const T& p2 = distortion[3];
    const T& k3 = distortion[4];
    const T r2 = x * x + y * y;
    const T radial = T(1) + r2 * (k1 + r2 * (k2 + r2 * k3));
    const T xd = x * radial + T(2) * p1 * x * y + p2 * (r2 + T(2) * x * x);
    const T yd = y * radial + p1 * (r2 + T(2) * y * y) + T(2) * p2 * x * y;
    residuals[0] = intrinsics[0] * xd + intrinsics[2] - T(observed_px_.x());
    residuals[1] = intrinsics[1] * yd + intrinsics[3] - T(observed_px_.y());
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector2d& observed_px,
                                     const Eigen::Vector3d& corner_in_board) {
    return new ceres::AutoDiffCostFunction<BoardCornerReprojectionError, 2, 4, 5, 6, 6>(
        new BoardCornerReprojectionError(observed_px, corner_in_board));
  }

 private:
  Eigen::Vector2d observed_px_;
  Eigen::Vector3d corner_in_board_;
};

}  // namespace hair4d::calib::internal
