#include "core/geometry/camera.h"

#include <cassert>
#include <cmath>

namespace hair4d {

Eigen::Matrix3d Camera::K() const {
  Eigen::Matrix3d k;
  k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

bool Camera::HasDistortion() const {
  for (double d : distortion) {
    if (d != 0.0) return true;
  }
  return false;
}

Eigen::Vector2d Camera::ProjectCam(const Eigen::Vector3d& point_in_cam) const {
  double x = point_in_cam.x() / point_in_cam.z();
  double y = point_in_cam.y() / point_in_cam.z();
  if (HasDistortion()) {
    const double k1 = distortion[0], k2 = distortion[1], p1 = distortion[2], p2 = distortion[3],
                 k3 = distortion[4];
    const double r2 = x * x + y * y;
    const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
    const double xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
    const double yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
    x = xd;
    y = yd;
  }
  return {fx * x + cx, fy * y + cy};
}

std::optional<Eigen::Vector2d> Camera::Project(const Eigen::Vector3d& point_in_world) const {
  const Eigen::Vector3d p = CamFromWorld(point_in_world);
  if (p.z() <= 1e-9) return std::nullopt;
  return ProjectCam(p);
}

Eigen::Vector2d Camera::Normalize(const Eigen::Vector2d& pixel) const {
  const double xd = (pixel.x() - cx) / fx;
  const double yd = (pixel.y() - cy) / fy;
  if (!HasDistortion()) return {xd, yd};
  // Fixed-point inversion of the distortion model (as OpenCV's undistortPoints).
  const double k1 = distortion[0], k2 = distortion[1], p1 = distortion[2], p2 = distortion[3],
               k3 = distortion[4];
  double x = xd, y = yd;
  for (int i = 0; i < 20; ++i) {
    const double r2 = x * x + y * y;
    const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
    const double dx = 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
    const double dy = p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
    x = (xd - dx) / radial;
    y = (yd - dy) / radial;
  }
  return {x, y};
}

Eigen::Vector3d Camera::BackProjectCam(const Eigen::Vector2d& pixel, double depth_m) const {
  const Eigen::Vector2d n = Normalize(pixel);
  return {n.x() * depth_m, n.y() * depth_m, depth_m};
}

Camera LookAtCamera(const std::string& name, int width, int height, double focal_px,
                    const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                    const Eigen::Vector3d& up_world) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d x = z.cross(up_world);  // image right
  assert(x.norm() > 1e-9);
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);  // image down
  Camera cam;
  cam.name = name;
  cam.width = width;
  cam.height = height;
  cam.fx = cam.fy = focal_px;
  cam.cx = (width - 1) / 2.0;
  cam.cy = (height - 1) / 2.0;
  cam.R.row(0) = x.transpose();
  cam.R.row(1) = y.transpose();
  cam.R.row(2) = z.transpose();
  cam.t = -cam.R * eye;
  return cam;
}

}  // namespace hair4d
