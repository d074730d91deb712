#include "temporal/nonrigid_fit.h"

#include <ceres/ceres.h>
#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <functional>
#include <random>

#include "core/util/error.h"

namespace hair4d {
namespace {

constexpr double kGridSpacing_m = 0.002;  // template edges, as the issue asks
constexpr int kGridSide = 41;             // 8 cm × 8 cm patch
constexpr double kBumpAmplitude_m = 0.006;
constexpr double kBumpWavelength_m = 0.04;

// A wavy patch z = 0.8 + a sin(2πx/λ) sin(2πy/λ): curved in both directions, so
// correspondences are defined (a plane would let the fit slide along itself).
Eigen::Vector3d Surface(double x, double y) {
  const double k = 2 * M_PI / kBumpWavelength_m;
  return {x, y, 0.8 + kBumpAmplitude_m * std::sin(k * x) * std::sin(k * y)};
}

struct Patch {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<int, 3>> triangles;
};

Patch MakePatch() {
  Patch patch;
  const double half = 0.5 * (kGridSide - 1) * kGridSpacing_m;
  for (int r = 0; r < kGridSide; ++r) {
    for (int c = 0; c < kGridSide; ++c) {
      patch.vertices.push_back(Surface(c * kGridSpacing_m - half, r * kGridSpacing_m - half));
    }
  }
  for (int r = 0; r + 1 < kGridSide; ++r) {
    for (int c = 0; c + 1 < kGridSide; ++c) {
      const int i = r * kGridSide + c;
      patch.triangles.push_back({i, i + 1, i + kGridSide});
      patch.triangles.push_back({i + 1, i + kGridSide + 1, i + kGridSide});
    }
  }
  return patch;
}

// Dense target samples of the moved surface (0.5 mm), normals from the mesh.
SurfaceSamples DenseTarget(const std::function<Eigen::Vector3d(const Eigen::Vector3d&)>& motion) {
  Patch dense;
  const int side = 4 * kGridSide;
  const double step = kGridSpacing_m / 4;
  const double half = 0.5 * (side - 1) * step;
  for (int r = 0; r < side; ++r) {
    for (int c = 0; c < side; ++c)
      dense.vertices.push_back(motion(Surface(c * step - half, r * step - half)));
  }
  for (int r = 0; r + 1 < side; ++r) {
    for (int c = 0; c + 1 < side; ++c) {
      const int i = r * side + c;
      dense.triangles.push_back({i, i + 1, i + side});
      dense.triangles.push_back({i + 1, i + side + 1, i + side});
    }
  }
  SurfaceSamples target;
  target.points = dense.vertices;
  target.normals = VertexNormals(dense.vertices, dense.triangles);
  return target;
}

// Median vertex error over the inner part of the patch (the border has no
// target beyond it to pull against).
double MedianInnerError(const std::vector<Eigen::Vector3d>& fitted,
                        const std::vector<Eigen::Vector3d>& truth) {
  std::vector<double> errors;
  for (int r = 5; r < kGridSide - 5; ++r) {
    for (int c = 5; c < kGridSide - 5; ++c) {
      const int i = r * kGridSide + c;
      errors.push_back((fitted[i] - truth[i]).norm());
    }
  }
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  return errors[errors.size() / 2];
}

TEST(FitNonRigid, TracksARigidMotionOfACurvedPatch) {
  constexpr double kMaxMedianError_m = 0.5e-3;
  const Patch patch = MakePatch();
  const Eigen::Vector3d centre(0, 0, 0.8);
  const Eigen::Matrix3d rotation =
      Eigen::AngleAxisd(3.0 * M_PI / 180.0, Eigen::Vector3d(0.3, 1, 0.2).normalized())
          .toRotationMatrix();
  const Eigen::Vector3d shift(0.003, -0.002, 0.002);
  auto motion = [&](const Eigen::Vector3d& p) -> Eigen::Vector3d {
    return rotation * (p - centre) + centre + shift;
  };
  std::vector<Eigen::Vector3d> truth;
  for (const auto& v : patch.vertices) truth.push_back(motion(v));

  const NonRigidFitResult fit =
      FitNonRigid(patch.vertices, patch.triangles, DenseTarget(motion), NonRigidFitOptions{});
  const double before = MedianInnerError(patch.vertices, truth);
  const double after = MedianInnerError(fit.vertices, truth);
  EXPECT_GT(before, 3e-3);
  EXPECT_LT(after, kMaxMedianError_m) << "before " << before;
  EXPECT_LT(fit.summary.unmatched_share, 0.05);
  EXPECT_LT(fit.summary.mean_residual_m, 0.2e-3);
}

TEST(FitNonRigid, TracksASmoothBend) {
  constexpr double kMaxMedianError_m = 0.7e-3;
  const Patch patch = MakePatch();
  // Bend: z shifts with x² (up to 4 mm at the edges), plus a 2 mm slide in y.
  auto motion = [](const Eigen::Vector3d& p) -> Eigen::Vector3d {
    return {p.x(), p.y() + 0.002, p.z() + 0.004 * (p.x() / 0.04) * (p.x() / 0.04)};
  };
  std::vector<Eigen::Vector3d> truth;
  for (const auto& v : patch.vertices) truth.push_back(motion(v));
  const NonRigidFitResult fit =
      FitNonRigid(patch.vertices, patch.triangles, DenseTarget(motion), NonRigidFitOptions{});
  EXPECT_LT(MedianInnerError(fit.vertices, truth), kMaxMedianError_m)
      << "before " << MedianInnerError(patch.vertices, truth);
  EXPECT_EQ(fit.vertices.size(), patch.vertices.size());
}

// A flat patch at z = 0.8 m sliding 3 mm within its own plane: the depth samples of the
// moved patch are the same plane (0.5 mm apart), so a point-to-plane fit cannot see the motion.
struct FlatSlide {
  Patch patch;
  std::vector<Eigen::Vector3d> truth;  // each vertex after the slide
  SurfaceSamples target;
};

FlatSlide MakeFlatSlide() {
  FlatSlide s;
  s.patch = MakePatch();
  for (auto& v : s.patch.vertices) v.z() = 0.8;
  const Eigen::Vector3d slide(0.003, 0.001, 0.0);
  for (const auto& v : s.patch.vertices) s.truth.push_back(v + slide);
  for (int r = -100; r <= 100; ++r) {
    for (int c = -100; c <= 100; ++c) {
      s.target.points.push_back({c * 0.0005, r * 0.0005, 0.8});
      s.target.normals.push_back(Eigen::Vector3d::UnitZ());
    }
  }
  return s;
}

TEST(FitNonRigid, ViewingRaysFixTheSlideTheDepthCannotSee) {
  // The flat slide: rays from a camera at the origin through each vertex's true new
  // position (perfect image tracks of every 3rd vertex) fix it.
  const FlatSlide scene = MakeFlatSlide();
  const Patch& patch = scene.patch;
  const std::vector<Eigen::Vector3d>& truth = scene.truth;
  const SurfaceSamples& target = scene.target;
  std::vector<RayConstraint> rays;
  for (size_t v = 0; v < truth.size(); v += 3) {
    rays.push_back({static_cast<int>(v), Eigen::Vector3d::Zero(), truth[v].normalized()});
  }
  const NonRigidFitOptions options;
  const NonRigidFitResult depth_only =
      FitNonRigid(patch.vertices, patch.triangles, target, options);
  const NonRigidFitResult with_rays =
      FitNonRigid(patch.vertices, patch.triangles, target, options, rays);
  EXPECT_GT(MedianInnerError(depth_only.vertices, truth), 2.5e-3);
  EXPECT_LT(MedianInnerError(with_rays.vertices, truth), 0.3e-3)
      << "depth only " << MedianInnerError(depth_only.vertices, truth);
  EXPECT_EQ(with_rays.summary.rays, static_cast<int>(rays.size()));

  NonRigidFitOptions off = options;
  off.ray_weight = 0;
  EXPECT_EQ(FitNonRigid(patch.vertices, patch.triangles, target, off, rays).vertices,
            depth_only.vertices);
}

TEST(FitNonRigid, AnchorsFixTheSlideTheDepthCannotSeeAndAFarAnchorPullsOnlyLinearly) {
  // The flat slide; anchors at every 16th
  // vertex's true position (as the head's rigid motion gives them) fix the slide. A tenth of
  // them placed 3.6 cm off (hair that moved away from the head) moves the fit a little under
  // a 3 mm Huber loss, and several times more under plain least squares.
  const FlatSlide scene = MakeFlatSlide();
  const Patch& patch = scene.patch;
  const std::vector<Eigen::Vector3d>& truth = scene.truth;
  const SurfaceSamples& target = scene.target;
  std::vector<AnchorConstraint> anchors, some_far;
  for (size_t v = 0; v < truth.size(); v += 16) {
    anchors.push_back({static_cast<int>(v), truth[v], 1.0});
    some_far.push_back(anchors.back());
    if (some_far.size() % 10 == 0) some_far.back().point += Eigen::Vector3d(0.03, -0.02, 0);
  }
  const NonRigidFitOptions options;
  const NonRigidFitResult depth_only =
      FitNonRigid(patch.vertices, patch.triangles, target, options);
  const NonRigidFitResult anchored =
      FitNonRigid(patch.vertices, patch.triangles, target, options, {}, anchors);
  EXPECT_GT(MedianInnerError(depth_only.vertices, truth), 2.5e-3);
  EXPECT_LT(MedianInnerError(anchored.vertices, truth), 0.3e-3);
  EXPECT_EQ(anchored.summary.anchors, static_cast<int>(anchors.size()));

  NonRigidFitOptions robust = options;
  robust.anchor_loss_m = 0.003;
  const double huber = MedianInnerError(
      FitNonRigid(patch.vertices, patch.triangles, target, robust, {}, some_far).vertices, truth);
  NonRigidFitOptions plain = options;
  plain.anchor_loss_m = 0;
  const double least_squares = MedianInnerError(
      FitNonRigid(patch.vertices, patch.triangles, target, plain, {}, some_far).vertices, truth);
  EXPECT_LT(huber, 1.0e-3) << "least squares " << least_squares;
  EXPECT_GT(least_squares, 2 * huber) << "Huber " << huber;

  // Anchors 4 mm off the surface (a head pose wrong in depth): along the surface they still
  // fix the slide and leave the depth to the samples; in full they pull the graph (before the
  // detail step) off them.
  std::vector<AnchorConstraint> deep = anchors, deep_across = anchors;
  for (size_t i = 0; i < anchors.size(); ++i) {
    deep[i].point.z() += 0.004;
    deep_across[i] = deep[i];
    deep_across[i].normal = Eigen::Vector3d::UnitZ();
  }
  auto depth_error = [&](const NonRigidFitResult& fit) {
    std::vector<double> dz;
    for (const Eigen::Vector3d& v : fit.base_vertices) dz.push_back(std::abs(v.z() - 0.8));
    std::nth_element(dz.begin(), dz.begin() + dz.size() / 2, dz.end());
    return dz[dz.size() / 2];
  };
  const NonRigidFitResult across =
      FitNonRigid(patch.vertices, patch.triangles, target, options, {}, deep_across);
  const NonRigidFitResult full =
      FitNonRigid(patch.vertices, patch.triangles, target, options, {}, deep);
  EXPECT_LT(MedianInnerError(across.vertices, truth), 0.3e-3);
  EXPECT_LT(depth_error(across), 0.2e-3);
  EXPECT_GT(depth_error(full), 1e-3) << "along the surface " << depth_error(across);

  std::vector<AnchorConstraint> weightless = anchors;
  for (AnchorConstraint& a : weightless) a.weight = 0;
  EXPECT_EQ(FitNonRigid(patch.vertices, patch.triangles, target, options, {}, weightless).vertices,
            depth_only.vertices);
}

TEST(FitGraph, ContinuesFromGivenParametersOnTheSameGraph) {
  // Two steps of a growing bend on one graph built on the rest patch: the
  // second fit starts from the first's parameters, as the tracker does.
  constexpr double kMaxMedianError_m = 0.7e-3;
  const Patch patch = MakePatch();
  auto bend = [](double amount) {
    return [amount](const Eigen::Vector3d& p) -> Eigen::Vector3d {
      return {p.x(), p.y() + 0.001 * amount,
              p.z() + 0.003 * amount * (p.x() / 0.04) * (p.x() / 0.04)};
    };
  };
  const NonRigidFitOptions options;
  const DeformationGraph graph(patch.vertices, options.graph);
  const NonRigidFitResult one =
      FitGraph(graph, patch.triangles, DenseTarget(bend(1)), options, graph.IdentityParameters());
  ASSERT_EQ(static_cast<int>(one.parameters.size()), graph.num_nodes());
  const NonRigidFitResult two =
      FitGraph(graph, patch.triangles, DenseTarget(bend(2)), options, one.parameters);
  std::vector<Eigen::Vector3d> truth;
  for (const auto& v : patch.vertices) truth.push_back(bend(2)(v));
  EXPECT_LT(MedianInnerError(two.vertices, truth), kMaxMedianError_m)
      << "from the rest patch " << MedianInnerError(patch.vertices, truth);
  // The parameters returned reproduce the smooth vertices.
  EXPECT_LT((graph.DeformAll(two.parameters)[500] - two.base_vertices[500]).norm(), 1e-12);
}

TEST(RigidAlign, RecoversATranslationBeyondTheFitRadius) {
  // Point-to-point ICP slides slowly along a surface; its job is only to bring
  // the template within the non-rigid fit's radius (1 cm), which refines it.
  constexpr double kMaxError_m = 1e-3;
  const Patch patch = MakePatch();
  const Eigen::Vector3d shift(0.004, 0.002, 0.015);
  const Eigen::Isometry3d motion = RigidAlign(
      patch.vertices,
      DenseTarget([&](const Eigen::Vector3d& p) -> Eigen::Vector3d { return p + shift; }),
      RigidAlignOptions{});
  // Translation error plus the rotation error's effect 4 cm from the centre.
  EXPECT_LT((motion.translation() - shift).norm() +
                (motion.linear() - Eigen::Matrix3d::Identity()).norm() * 0.04,
            kMaxError_m)
      << motion.translation().transpose();
}

TEST(FitNonRigid, NoTargetLeavesTheTemplateAndReportsAllUnmatched) {
  const Patch patch = MakePatch();
  const NonRigidFitResult fit =
      FitNonRigid(patch.vertices, patch.triangles, SurfaceSamples{}, NonRigidFitOptions{});
  EXPECT_EQ(fit.vertices, patch.vertices);
  EXPECT_DOUBLE_EQ(fit.summary.unmatched_share, 1.0);
}

TEST(NonRigidFitOptions, ValidateNamesTheField) {
  NonRigidFitOptions options;
  options.max_distance_m = -1;
  try {
    options.Validate();
    FAIL() << "expected OptionsError";
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find("max_distance_m"), std::string::npos) << e.what();
  }
  options = NonRigidFitOptions{};
  options.smooth_weights = {1.0};
  EXPECT_THROW(options.Validate(), OptionsError);
  options = NonRigidFitOptions{};
  options.fit_vertex_stride = 0;
  try {
    options.Validate();
    FAIL() << "expected OptionsError";
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find("fit_vertex_stride"), std::string::npos) << e.what();
  }
  RigidAlignOptions align;
  align.trim_share = 0;
  try {
    align.Validate();
    FAIL() << "expected OptionsError";
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find("trim_share"), std::string::npos) << e.what();
  }
}

TEST(DeformationGraph, NodesAreSpacedAndWeightsSumToOne) {
  const Patch patch = MakePatch();
  DeformationGraphOptions options;
  const DeformationGraph graph(patch.vertices, options);
  ASSERT_GT(graph.num_nodes(), 20);
  for (int a = 0; a < graph.num_nodes(); ++a) {
    for (int b = a + 1; b < graph.num_nodes(); ++b) {
      EXPECT_GE((graph.nodes()[a] - graph.nodes()[b]).norm(), options.node_spacing_m);
    }
  }
  for (size_t v = 0; v < patch.vertices.size(); ++v) {
    double sum = 0;
    for (double w : graph.VertexWeights(static_cast<int>(v))) sum += w;
    EXPECT_NEAR(sum, 1.0, 1e-12);
  }
  // Identity parameters leave every vertex in place.
  const auto moved = graph.DeformAll(graph.IdentityParameters());
  for (size_t v = 0; v < moved.size(); ++v) EXPECT_LT((moved[v] - patch.vertices[v]).norm(), 1e-12);
}

// Ceres gradient checks of the three cost functors at random parameters.
TEST(CostFunctors, PassGradientCheck) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.1);
  std::vector<std::array<double, 12>> params(2);
  for (auto& p : params) {
    for (int i = 0; i < 12; ++i) p[i] = (i % 4 == 0 && i < 9 ? 1.0 : 0.0) + noise(rng);
  }
  ceres::NumericDiffOptions numeric;

  auto* fit = new internal::FitResidual;
  fit->rest = {0.01, 0.02, 0.8};
  fit->point = {0.012, 0.018, 0.81};
  fit->normal = Eigen::Vector3d(0.1, 0.2, 1).normalized();
  fit->nodes = {{0.0, 0.0, 0.8}, {0.02, 0.01, 0.79}};
  fit->weights = {0.6, 0.4};
  fit->sqrt_point_weight = std::sqrt(0.1);
  fit->sqrt_plane_weight = 1.0;
  ceres::DynamicAutoDiffCostFunction<internal::FitResidual, 4> fit_cost(fit);
  fit_cost.AddParameterBlock(12);
  fit_cost.AddParameterBlock(12);
  fit_cost.SetNumResiduals(4);
  std::vector<double*> blocks = {params[0].data(), params[1].data()};
  const std::vector<const ceres::Manifold*>* no_manifolds = nullptr;
  ceres::GradientChecker fit_checker(&fit_cost, no_manifolds, numeric);
  ceres::GradientChecker::ProbeResults results;
  EXPECT_TRUE(fit_checker.Probe(blocks.data(), 1e-6, &results)) << results.error_log;

  // The analytic version FitNonRigid uses.
  internal::FitCost analytic(*fit);
  ceres::GradientChecker analytic_checker(&analytic, no_manifolds, numeric);
  EXPECT_TRUE(analytic_checker.Probe(blocks.data(), 1e-6, &results)) << results.error_log;

  // The viewing-ray residual: analytic Jacobians against numeric ones, and
  // its value is the moved vertex's distance from the ray.
  // (Two directions: the rows across the ray are built differently near the x axis.)
  const Eigen::Vector3d origin(0.05, -0.02, 0.0);
  for (const Eigen::Vector3d& direction :
       {Eigen::Vector3d(0.1, 0.05, 1).normalized(), Eigen::Vector3d(1, 0.1, -0.05).normalized()}) {
    internal::RayCost ray(origin, direction, 2.0, fit->rest, fit->nodes, fit->weights);
    ceres::GradientChecker ray_checker(&ray, no_manifolds, numeric);
    EXPECT_TRUE(ray_checker.Probe(blocks.data(), 1e-6, &results)) << results.error_log;
    ASSERT_EQ(ray.num_residuals(), 2);
    double ray_residual[2];
    ASSERT_TRUE(ray.Evaluate(blocks.data(), ray_residual, nullptr));
    Eigen::Vector3d moved = Eigen::Vector3d::Zero();
    for (int i = 0; i < 2; ++i) {
      double one[3];
      ApplyNode(params[i].data(), fit->rest.data(), fit->nodes[i].data(), one);
      moved += fit->weights[i] * Eigen::Vector3d(one[0], one[1], one[2]);
    }
    const Eigen::Vector3d off = moved - origin;
    const double distance = (off - off.dot(direction) * direction).norm();
    EXPECT_GT(distance, 1e-3);
    EXPECT_NEAR(Eigen::Vector2d(ray_residual[0], ray_residual[1]).norm(), 2.0 * distance, 1e-12);
  }

  ceres::AutoDiffCostFunction<internal::RigidResidual, 6, 12> rigid_cost(
      new internal::RigidResidual{0.5});
  ceres::GradientChecker rigid_checker(&rigid_cost, no_manifolds, numeric);
  EXPECT_TRUE(rigid_checker.Probe(blocks.data(), 1e-6, &results)) << results.error_log;

  ceres::AutoDiffCostFunction<internal::SmoothResidual, 3, 12, 12> smooth_cost(
      new internal::SmoothResidual{{0, 0, 0.8}, {0.01, 0.0, 0.8}, 3.0});
  ceres::GradientChecker smooth_checker(&smooth_cost, no_manifolds, numeric);
  EXPECT_TRUE(smooth_checker.Probe(blocks.data(), 1e-6, &results)) << results.error_log;
}

}  // namespace
}  // namespace hair4d
