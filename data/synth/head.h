// The synthetic head: an axis-aligned ellipsoid in the head frame.
//
// Head frame: metres, origin at the head centre, x toward the head's left ear
// (image right in a frontal view), y up, z forward (toward the face). At rest the
// head frame equals the world frame. The world pose of the head at time t comes
// from data/synth/motion.h.
#pragma once

#include <Eigen/Core>
#include <optional>

namespace hair4d::synth {

struct Ellipsoid {
  // Semi-axes in metres (x: half width, y: half height, z: half depth).
  Eigen::Vector3d semi_axes_m{0.075, 0.11, 0.095};

  // Value of |p / a|^2 - 1: negative inside, zero on the surface.
  double Implicit(const Eigen::Vector3d& p) const {
    return p.cwiseQuotient(semi_axes_m).squaredNorm() - 1.0;
  }
  bool Contains(const Eigen::Vector3d& p) const { return Implicit(p) < 0.0; }

  // Outward unit normal at (or near) a surface point.
  Eigen::Vector3d Normal(const Eigen::Vector3d& p) const {
    return p.cwiseQuotient(semi_axes_m.cwiseProduct(semi_axes_m)).normalized();
  }

  // Point on the surface along the ray from the centre through `direction`.
  Eigen::Vector3d RadialSurfacePoint(const Eigen::Vector3d& direction) const {
    return direction / direction.cwiseQuotient(semi_axes_m).norm();
  }

  // Approximate signed distance to the surface (exact on the axes; positive
  // outside), from the radial scale: (1 - 1/s) |p| with s = |p / a|.
  double ApproxDistance(const Eigen::Vector3d& p) const;

  // Nearest ray parameter s > min_s with origin + s * dir on the surface, or
  // nullopt. `dir` need not be unit length.
  std::optional<double> Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                                  double min_s = 0.0) const;

  // The ellipsoid grown by `margin_m` along the axes (semi-axes + margin).
  Ellipsoid Inflated(double margin_m) const {
    Ellipsoid e;
    e.semi_axes_m = semi_axes_m.array() + margin_m;
    return e;
  }
};

}  // namespace hair4d::synth
