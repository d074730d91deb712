#include "temporal/thin_plate_spline.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "core/util/error.h"

namespace hair4d {
namespace {

constexpr double kExact_m = 1e-9;  // "exactly": far below any tracking tolerance

// `n` points spread over a 20 cm box around a head-sized centre (deterministic).
std::vector<Eigen::Vector3d> BoxPoints(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < n; ++i) points.emplace_back(0.05 + u(rng), 1.6 + u(rng), 0.8 + u(rng));
  return points;
}

// A smooth non-affine warp, a few millimetres.
Eigen::Vector3d Bend(const Eigen::Vector3d& p) {
  return p + 0.004 * Eigen::Vector3d(std::sin(20 * p.y()), std::cos(15 * p.z()),
                                     std::sin(12 * p.x() + 10 * p.y()));
}

TEST(ThinPlateSpline, InterpolatesItsControlPointsExactlyWithoutSmoothing) {
  const std::vector<Eigen::Vector3d> sources = BoxPoints(200, 1);
  std::vector<Eigen::Vector3d> targets;
  for (const auto& p : sources) targets.push_back(Bend(p));
  const ThinPlateSpline spline(sources, targets, ThinPlateSplineOptions{});
  ASSERT_TRUE(spline.fitted()) << spline.summary().failure;
  EXPECT_EQ(spline.summary().control_points, 200);
  for (size_t i = 0; i < sources.size(); ++i) {
    EXPECT_LT((spline.Evaluate(sources[i]) - targets[i]).norm(), kExact_m) << i;
  }
  // Between the control points it follows the smooth warp (not exact).
  for (const auto& p : BoxPoints(50, 2)) {
    if ((p - Eigen::Vector3d(0.05, 1.6, 0.8)).cwiseAbs().maxCoeff() > 0.07) continue;
    EXPECT_LT((spline.Evaluate(p) - Bend(p)).norm(), 1.5e-3);
  }
}

TEST(ThinPlateSpline, ReproducesAnAffineMotionExactlyForAnySmoothing) {
  Eigen::Affine3d motion = Eigen::Translation3d(0.01, -0.02, 0.005) *
                           Eigen::AngleAxisd(0.6, Eigen::Vector3d(0.2, 1, 0.1).normalized()) *
                           Eigen::Scaling(1.05, 0.97, 1.0);
  const std::vector<Eigen::Vector3d> sources = BoxPoints(120, 3);
  std::vector<Eigen::Vector3d> targets;
  for (const auto& p : sources) targets.push_back(motion * p);
  for (double lambda : {0.0, 0.001, 0.1, 10.0}) {
    ThinPlateSplineOptions options;
    options.regularisation = lambda;
    const ThinPlateSpline spline(sources, targets, options);
    ASSERT_TRUE(spline.fitted()) << spline.summary().failure;
    for (const auto& p : BoxPoints(40, 4)) {
      EXPECT_LT((spline.Evaluate(p) - motion * p).norm(), kExact_m) << "lambda " << lambda;
    }
    for (size_t i = 0; i < sources.size(); ++i) {
      EXPECT_LT((spline.Evaluate(sources[i]) - targets[i]).norm(), kExact_m);
    }
    EXPECT_NEAR(spline.BendingEnergy(), 0.0, 1e-12) << "lambda " << lambda;
  }
}

TEST(ThinPlateSpline, SmoothingBendsANoisyFieldLess) {
  const std::vector<Eigen::Vector3d> sources = BoxPoints(300, 5);
  std::mt19937 rng(6);
  std::normal_distribution<double> noise(0.0, 0.001);  // 1 mm of track noise
  std::vector<Eigen::Vector3d> targets;
  for (const auto& p : sources) {
    targets.push_back(p + Eigen::Vector3d(0.01, 0, 0) +
                      Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
  }
  double previous_energy = 0.0, previous_misfit = 0.0;
  for (double lambda : {0.0, 0.01, 0.1}) {
    ThinPlateSplineOptions options;
    options.regularisation = lambda;
    const ThinPlateSpline spline(sources, targets, options);
    ASSERT_TRUE(spline.fitted());
    double misfit = 0.0;
    for (size_t i = 0; i < sources.size(); ++i) {
      misfit += (spline.Evaluate(sources[i]) - targets[i]).squaredNorm();
    }
    // The error against the noise-free motion (a 10 mm shift), between the control points.
    double error = 0.0;
    const std::vector<Eigen::Vector3d> probes = BoxPoints(100, 7);
    for (const auto& p : probes) {
      error += (spline.Displacement(p) - Eigen::Vector3d(0.01, 0, 0)).norm();
    }
    error /= probes.size();
    const double energy = spline.BendingEnergy();
    if (lambda == 0.0) {
      EXPECT_LT(misfit, 1e-15);
      EXPECT_GT(energy, 0.0);
    } else {
      EXPECT_LT(energy, 0.5 * previous_energy) << "lambda " << lambda;
      EXPECT_GT(misfit, previous_misfit);
      EXPECT_LT(error, 1e-3) << "lambda " << lambda;  // under the noise's 1.6 mm norm
    }
    previous_energy = energy;
    previous_misfit = misfit;
  }
}

TEST(ThinPlateSpline, SubsamplesDeterministicallyAboveTheCap) {
  const std::vector<Eigen::Vector3d> sources = BoxPoints(1000, 8);
  std::vector<Eigen::Vector3d> targets;
  for (const auto& p : sources) targets.push_back(Bend(p));
  ThinPlateSplineOptions options;
  options.max_control_points = 300;
  const ThinPlateSpline a(sources, targets, options), b(sources, targets, options);
  ASSERT_TRUE(a.fitted());
  EXPECT_EQ(a.summary().correspondences, 1000);
  EXPECT_EQ(a.summary().control_points, 300);
  ASSERT_EQ(a.control_points().size(), 300u);
  EXPECT_EQ(a.control_points().front(), sources.front());
  const Eigen::Vector3d probe(0.06, 1.61, 0.79);
  EXPECT_EQ(a.Evaluate(probe), b.Evaluate(probe));
  // The kept control points are interpolated.
  for (const auto& c : a.control_points()) EXPECT_LT((a.Evaluate(c) - Bend(c)).norm(), kExact_m);
}

TEST(ThinPlateSpline, DegenerateInputIsAnUnfittedIdentityNotAnException) {
  const Eigen::Vector3d probe(0.1, 0.2, 0.3);
  {
    const ThinPlateSpline none({}, {}, ThinPlateSplineOptions{});
    EXPECT_FALSE(none.fitted());
    EXPECT_EQ(none.Evaluate(probe), probe);
  }
  {
    const std::vector<Eigen::Vector3d> three = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    const ThinPlateSpline spline(three, three, ThinPlateSplineOptions{});
    EXPECT_FALSE(spline.fitted());
    EXPECT_NE(spline.summary().failure.find("fewer than 4"), std::string::npos);
  }
  {
    std::vector<Eigen::Vector3d> plane, moved;
    for (int i = 0; i < 5; ++i) {
      for (int j = 0; j < 5; ++j) {
        plane.emplace_back(0.01 * i, 0.01 * j, 0.8);
        moved.push_back(plane.back() + Eigen::Vector3d(0, 0, 0.01));
      }
    }
    const ThinPlateSpline spline(plane, moved, ThinPlateSplineOptions{});
    EXPECT_FALSE(spline.fitted());
    EXPECT_NE(spline.summary().failure.find("plane"), std::string::npos);
    EXPECT_EQ(spline.Displacement(probe), Eigen::Vector3d::Zero());
  }
  {
    std::vector<Eigen::Vector3d> sources = BoxPoints(10, 9);
    sources.push_back(sources.front());  // a repeated point with a different target
    std::vector<Eigen::Vector3d> targets = sources;
    targets.back() += Eigen::Vector3d(0.01, 0, 0);
    const ThinPlateSpline spline(sources, targets, ThinPlateSplineOptions{});
    EXPECT_FALSE(spline.fitted());
    EXPECT_NE(spline.summary().failure.find("singular"), std::string::npos);
  }
  EXPECT_THROW(ThinPlateSpline(BoxPoints(5, 1), BoxPoints(4, 1), ThinPlateSplineOptions{}),
               OptionsError);
}

TEST(ThinPlateSplineOptions, OutOfRangeValuesAreNamed) {
  auto expect_named = [](const ThinPlateSplineOptions& options, const std::string& field) {
    try {
      options.Validate();
      ADD_FAILURE() << field << " accepted";
    } catch (const OptionsError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  ThinPlateSplineOptions options;
  options.regularisation = -1e-3;
  expect_named(options, "regularisation");
  options = ThinPlateSplineOptions{};
  options.max_control_points = 3;
  expect_named(options, "max_control_points");
  options.max_control_points = 4001;
  expect_named(options, "max_control_points");
}

}  // namespace
}  // namespace hair4d
