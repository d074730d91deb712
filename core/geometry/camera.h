// Pinhole camera with OpenCV's conventions: x right, y down, z forward;
// extrinsics are cam_from_world (X_cam = R * X_world + t); pixel (0,0) is the
// centre of the top-left pixel; depth is z in the camera frame, in metres.
// Distortion is OpenCV's (k1, k2, p1, p2, k3) on normalised coordinates.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <optional>
#include <string>

namespace hair4d {

struct Camera {
  std::string name;
  int width = 0;                                    // pixels
  int height = 0;                                   // pixels
  double fx = 0, fy = 0, cx = 0, cy = 0;            // pixels
  std::array<double, 5> distortion{0, 0, 0, 0, 0};  // k1 k2 p1 p2 k3
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // cam_from_world rotation
  Eigen::Vector3d t = Eigen::Vector3d::Zero();      // cam_from_world translation, metres
  double time_offset_s = 0.0;                       // added to frame time k / frame_rate_hz

  Eigen::Matrix3d K() const;
  bool HasDistortion() const;

  // Camera centre in world coordinates: -R^T t.
  Eigen::Vector3d Center() const { return -R.transpose() * t; }
  // Optical axis (camera +z) in world coordinates.
  Eigen::Vector3d OpticalAxis() const { return R.row(2).transpose(); }

  Eigen::Vector3d CamFromWorld(const Eigen::Vector3d& point_in_world) const {
    return R * point_in_world + t;
  }
  Eigen::Vector3d WorldFromCam(const Eigen::Vector3d& point_in_cam) const {
    return R.transpose() * (point_in_cam - t);
  }

  // Pixel of a point in camera coordinates (z > 0 expected), with distortion.
  Eigen::Vector2d ProjectCam(const Eigen::Vector3d& point_in_cam) const;
  // Pixel of a world point; std::nullopt when behind the camera (z <= 1e-9).
  std::optional<Eigen::Vector2d> Project(const Eigen::Vector3d& point_in_world) const;

  // Point in camera coordinates with depth z at pixel (undistorts when needed).
  Eigen::Vector3d BackProjectCam(const Eigen::Vector2d& pixel, double depth_m) const;
  // World point at depth z (along the optical axis) seen at pixel.
  Eigen::Vector3d BackProject(const Eigen::Vector2d& pixel, double depth_m) const {
    return WorldFromCam(BackProjectCam(pixel, depth_m));
  }
  // Normalised coordinates (x/z, y/z) of a pixel, undistorted.
  Eigen::Vector2d Normalize(const Eigen::Vector2d& pixel) const;

  bool InImage(const Eigen::Vector2d& pixel, double margin_px = 0.0) const {
    return pixel.x() >= -0.5 + margin_px && pixel.y() >= -0.5 + margin_px &&
           pixel.x() < width - 0.5 - margin_px && pixel.y() < height - 0.5 - margin_px;
  }
};

// Camera looking from `eye` at `target` with image-up close to -`up_world`
// (so world `up` appears upward in the image). Used by rig presets and tests.
Camera LookAtCamera(const std::string& name, int width, int height, double focal_px,
                    const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                    const Eigen::Vector3d& up_world);

}  // namespace hair4d
