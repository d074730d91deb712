#include "data/synth/head.h"

#include <cmath>

namespace hair4d::synth {

double Ellipsoid::ApproxDistance(const Eigen::Vector3d& p) const {
  const double s = p.cwiseQuotient(semi_axes_m).norm();
  if (s <= 1e-12) return -semi_axes_m.minCoeff();
  return (1.0 - 1.0 / s) * p.norm();
}

std::optional<double> Ellipsoid::Intersect(const Eigen::Vector3d& origin,
                                           const Eigen::Vector3d& dir, double min_s) const {
  const Eigen::Vector3d o = origin.cwiseQuotient(semi_axes_m);
  const Eigen::Vector3d d = dir.cwiseQuotient(semi_axes_m);
  const double a = d.squaredNorm();
  const double b = o.dot(d);
  const double c = o.squaredNorm() - 1.0;
  const double disc = b * b - a * c;
  if (disc < 0.0 || a <= 0.0) return std::nullopt;
  const double root = std::sqrt(disc);
  const double s0 = (-b - root) / a;
  if (s0 > min_s) return s0;
  const double s1 = (-b + root) / a;
  if (s1 > min_s) return s1;
  return std::nullopt;
}

}  // namespace hair4d::synth
