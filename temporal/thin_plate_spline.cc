#include "temporal/thin_plate_spline.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>

#include "core/util/error.h"

namespace hair4d {

void ThinPlateSplineOptions::Validate() const {
  auto fail = [](const std::string& field, double value, const std::string& rule) {
    throw OptionsError("ThinPlateSplineOptions." + field, std::to_string(value) + " " + rule);
  };
  if (!(regularisation >= 0) || !std::isfinite(regularisation)) {
    fail("regularisation", regularisation, "must be >= 0");
  }
  if (max_control_points < 4 || max_control_points > 4000) {
    fail("max_control_points", max_control_points, "must be in [4, 4000]");
  }
}

namespace {

// Below this share of the largest spread (eigenvalues of the covariance, so the square of a
// length ratio of 1e-5) the points count as lying on a plane.
constexpr double kMinSpreadRatio = 1e-10;
// A solution whose residual exceeds this share of the right-hand side is a singular system.
constexpr double kMaxRelativeResidual = 1e-6;

}  // namespace

ThinPlateSpline::ThinPlateSpline(const std::vector<Eigen::Vector3d>& sources,
                                 const std::vector<Eigen::Vector3d>& targets,
                                 const ThinPlateSplineOptions& options) {
  options.Validate();
  if (sources.size() != targets.size()) {
    throw OptionsError("ThinPlateSpline", std::to_string(sources.size()) + " sources for " +
                                              std::to_string(targets.size()) + " targets");
  }
  const auto start = std::chrono::steady_clock::now();
  auto finish = [&](const std::string& failure) {
    summary_.fitted = failure.empty();
    summary_.failure = failure;
    if (!summary_.fitted) {
      controls_.clear();
      normalised_.clear();
      weights_.resize(0, 3);
    }
    summary_.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  const int n_in = static_cast<int>(sources.size());
  summary_.correspondences = n_in;
  if (n_in < 4) {
    finish("fewer than 4 correspondences");
    return;
  }

  // Deterministic subsampling, evenly in input order.
  const int n = std::min(n_in, options.max_control_points);
  std::vector<int> keep(n);
  for (int i = 0; i < n; ++i) keep[i] = static_cast<int>((static_cast<int64_t>(i) * n_in) / n);
  controls_.resize(n);
  std::vector<Eigen::Vector3d> displacement(n);
  for (int i = 0; i < n; ++i) {
    controls_[i] = sources[keep[i]];
    displacement[i] = targets[keep[i]] - sources[keep[i]];
  }
  summary_.control_points = n;

  // Normalised coordinates x̂ = (x − centre)/scale keep the system well conditioned.
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& c : controls_) centre += c;
  centre /= n;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (const auto& c : controls_) covariance += (c - centre) * (c - centre).transpose();
  covariance /= n;
  const Eigen::Vector3d spread =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(covariance,
                                                     Eigen::EigenvaluesOnly)
          .eigenvalues();  // ascending
  if (!(spread(2) > 0) || spread(0) <= kMinSpreadRatio * spread(2)) {
    {
      finish("control points on one plane or line");
      return;
    }
  }
  const double scale = std::sqrt(covariance.trace());
  centre_ = centre;
  scale_ = scale;
  normalised_.resize(n);
  for (int i = 0; i < n; ++i) normalised_[i] = (controls_[i] - centre) / scale;

  const int m = n + 4;
  Eigen::MatrixXd system = Eigen::MatrixXd::Zero(m, m);
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(m, 3);
  const double lambda = options.regularisation / scale;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d& ci = normalised_[i];
    for (int j = i + 1; j < n; ++j) {
      const double r = (normalised_[j] - ci).norm();
      system(i, j) = r;
      system(j, i) = r;
    }
    system(i, i) = -lambda;  // K is conditionally negative definite: smoothing is −λI
    for (int k = 0; k < 3; ++k) {
      system(i, n + k) = ci(k);
      system(n + k, i) = ci(k);
    }
    system(i, n + 3) = 1.0;
    system(n + 3, i) = 1.0;
    rhs.row(i) = displacement[i].transpose();
  }
  const Eigen::MatrixXd solution = system.partialPivLu().solve(rhs);
  if (!solution.allFinite() ||
      (system * solution - rhs).norm() > kMaxRelativeResidual * rhs.norm()) {
    {
      finish("singular system (repeated control points?)");
      return;
    }
  }
  weights_ = solution.topRows(n);
  // Affine part in normalised coordinates: d(x̂) = L x̂ + o.
  linear_ = solution.block(n, 0, 3, 3).transpose();
  offset_ = solution.row(n + 3).transpose();
  finish("");
}

Eigen::Vector3d ThinPlateSpline::Evaluate(const Eigen::Vector3d& x) const {
  if (!summary_.fitted) return x;
  const Eigen::Vector3d xn = (x - centre_) / scale_;
  Eigen::Vector3d d = linear_ * xn + offset_;
  for (size_t i = 0; i < controls_.size(); ++i) {
    const double r = (normalised_[i] - xn).norm();
    d += r * weights_.row(static_cast<int>(i)).transpose();
  }
  return x + d;
}

double ThinPlateSpline::BendingEnergy() const {
  if (!summary_.fitted) return 0.0;
  double energy = 0.0;
  const int n = static_cast<int>(controls_.size());
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const double r = (normalised_[i] - normalised_[j]).norm();
      energy -= 2.0 * r * weights_.row(i).dot(weights_.row(j));
    }
  }
  return energy;
}

}  // namespace hair4d
