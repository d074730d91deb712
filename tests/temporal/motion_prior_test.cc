#include "temporal/motion_prior.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/util/error.h"

namespace hair4d {
namespace {

constexpr double kTriangulation_m = 1e-9;  // exact rays meet exactly
constexpr double kNodeMove_m = 1e-6;       // a spline through a translation reproduces it

// Two cameras 0.5 m apart, 1 m in front of the points.
const Eigen::Vector3d kCameraA(-0.25, 0, 0), kCameraB(0.25, 0, 0);

void AddRay(int vertex, const Eigen::Vector3d& camera, const Eigen::Vector3d& point,
            std::vector<RayConstraint>* rays) {
  RayConstraint ray;
  ray.vertex = vertex;
  ray.origin = camera;
  ray.direction = (point - camera).normalized();
  rays->push_back(ray);
}

// A 12 cm × 12 cm curved sheet of vertices 2 mm apart, 1 m from the cameras.
std::vector<Eigen::Vector3d> Sheet() {
  std::vector<Eigen::Vector3d> points;
  for (int r = 0; r <= 60; ++r) {
    for (int c = 0; c <= 60; ++c) {
      const double x = -0.06 + 0.002 * c, y = -0.06 + 0.002 * r;
      points.emplace_back(x, y, 1.0 + 0.03 * std::cos(10 * x) * std::cos(8 * y));
    }
  }
  return points;
}

TEST(TriangulateRays, KeepsVerticesSeenTwiceWhoseRaysMeet) {
  std::vector<RayConstraint> rays;
  const Eigen::Vector3d p0(0.01, 0.02, 1.0), p1(-0.03, 0.01, 0.95), p2(0, 0, 1);
  AddRay(7, kCameraA, p0, &rays);
  AddRay(3, kCameraA, p1, &rays);
  AddRay(7, kCameraB, p0, &rays);
  AddRay(3, kCameraB, p1 + Eigen::Vector3d(0, 0.01, 0), &rays);  // misses p1's other ray by 1 cm
  AddRay(5, kCameraB, p2, &rays);                                // one view only
  std::vector<int> vertices;
  std::vector<Eigen::Vector3d> points;
  TriangulateRays(rays, 0.002, &vertices, &points);
  ASSERT_EQ(vertices, std::vector<int>({7}));
  EXPECT_LT((points[0] - p0).norm(), kTriangulation_m);
  TriangulateRays(rays, 0.1, &vertices, &points);
  EXPECT_EQ(vertices, std::vector<int>({3, 7}));
}

TEST(TpsMotionPrior, MovesNodesNearTheTracksByTheirMotionAndLeavesFarNodes) {
  const std::vector<Eigen::Vector3d> sheet = Sheet();
  const DeformationGraph graph(sheet, DeformationGraphOptions{});
  const std::vector<NodeParameters> predicted = graph.IdentityParameters();
  // The true motion: 15 mm sideways, more than the fit's correspondence radius. Only
  // the left half of the sheet (x < 0) has tracks.
  const Eigen::Vector3d shift(0.015, -0.005, 0.002);
  std::vector<RayConstraint> rays;
  for (size_t v = 0; v < sheet.size(); v += 3) {
    if (sheet[v].x() >= 0) continue;
    AddRay(static_cast<int>(v), kCameraA, sheet[v] + shift, &rays);
    AddRay(static_cast<int>(v), kCameraB, sheet[v] + shift, &rays);
  }
  TpsPriorOptions options;
  options.enabled = true;
  options.radius_m = 0.02;
  TpsPriorSummary summary;
  const std::vector<NodeParameters> moved =
      TpsMotionPrior(graph, predicted, rays, options, &summary);
  ASSERT_TRUE(summary.applied);
  EXPECT_GT(summary.correspondences, 500);
  EXPECT_EQ(summary.control_points, options.max_control_points);
  EXPECT_NEAR(summary.median_displacement_m, shift.norm(), kTriangulation_m * 1e3);
  int near = 0, far = 0;
  for (int j = 0; j < graph.num_nodes(); ++j) {
    const Eigen::Vector3d t(moved[j][9], moved[j][10], moved[j][11]);
    for (int k = 0; k < 9; ++k) EXPECT_EQ(moved[j][k], predicted[j][k]);  // A unchanged
    if (graph.nodes()[j].x() < -0.002) {                                  // among the tracks
      EXPECT_LT((t - shift).norm(), kNodeMove_m) << "node " << j;
      ++near;
    } else if (graph.nodes()[j].x() > 0.02) {  // beyond the radius from every track
      EXPECT_EQ(t, Eigen::Vector3d::Zero()) << "node " << j;
      ++far;
    }
  }
  EXPECT_GT(near, 3);
  EXPECT_GT(far, 3);
  EXPECT_GE(summary.nodes_moved, near);
  EXPECT_LE(summary.nodes_moved, graph.num_nodes() - far);
}

TEST(TpsMotionPrior, OffOrWithoutEnoughTracksReturnsThePrediction) {
  const std::vector<Eigen::Vector3d> sheet = Sheet();
  const DeformationGraph graph(sheet, DeformationGraphOptions{});
  std::vector<NodeParameters> predicted = graph.IdentityParameters();
  predicted[0][9] = 0.001;
  std::vector<RayConstraint> rays;
  for (int v = 0; v < 3; ++v) {  // three vertices: too few for the spline
    AddRay(v * 100, kCameraA, sheet[v * 100], &rays);
    AddRay(v * 100, kCameraB, sheet[v * 100], &rays);
  }
  TpsPriorOptions options;
  TpsPriorSummary summary;
  EXPECT_EQ(TpsMotionPrior(graph, predicted, rays, options, &summary), predicted);  // off
  EXPECT_FALSE(summary.applied);
  options.enabled = true;
  EXPECT_EQ(TpsMotionPrior(graph, predicted, rays, options, &summary), predicted);
  EXPECT_FALSE(summary.applied);
  EXPECT_EQ(summary.correspondences, 3);
  EXPECT_EQ(TpsMotionPrior(graph, predicted, {}, options, &summary), predicted);
}

// The head prior: the upper nodes move exactly as the head, the lower quarter keeps the
// constant-velocity prediction, and the mesh under the upper nodes follows the rigid motion.
TEST(HeadMotionPrior, MovesTheUpperNodesWithTheHeadAndLeavesTheLowerOnes) {
  const std::vector<Eigen::Vector3d> sheet = Sheet();
  const DeformationGraph graph(sheet, DeformationGraphOptions{});
  const std::vector<NodeParameters> last = graph.IdentityParameters();
  std::vector<NodeParameters> predicted = last;
  for (NodeParameters& p : predicted) p[9] += 0.001;  // the prediction: 1 mm along x
  HeadMotion head;
  head.motion = Eigen::Isometry3d::Identity();
  head.motion->linear() = Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY()).toRotationMatrix();
  head.motion->translation() = Eigen::Vector3d(0.0, 0.004, -0.003);
  const std::vector<NodeParameters> out = HeadMotionPrior(graph, last, predicted, head);
  ASSERT_EQ(out.size(), last.size());
  std::vector<double> heights;
  for (const auto& g : graph.nodes()) heights.push_back(g.y());
  std::vector<double> sorted = heights;
  std::sort(sorted.begin(), sorted.end());
  const double lo = sorted[(sorted.size() - 1) / 4], hi = sorted[3 * (sorted.size() - 1) / 4];
  int upper = 0, lower = 0;
  for (int j = 0; j < graph.num_nodes(); ++j) {
    const Eigen::Vector3d g = graph.nodes()[j];
    const Eigen::Vector3d moved = g + Eigen::Vector3d(out[j][9], out[j][10], out[j][11]);
    if (heights[j] >= hi) {
      ++upper;
      EXPECT_LT((moved - *head.motion * g).norm(), 1e-12) << j;
      Eigen::Matrix3d a;
      for (int k = 0; k < 9; ++k) a(k / 3, k % 3) = out[j][k];
      EXPECT_LT((a - head.motion->linear()).norm(), 1e-12) << j;
    } else if (heights[j] <= lo) {
      ++lower;
      EXPECT_EQ(out[j], predicted[j]) << j;
    }
  }
  EXPECT_GT(upper, 0);
  EXPECT_GT(lower, 0);
  // A vertex among upper nodes only moves rigidly.
  const std::vector<Eigen::Vector3d> deformed = graph.DeformAll(out);
  const int top = static_cast<int>(sheet.size()) - 31;  // the top row's middle vertex
  EXPECT_LT((deformed[top] - *head.motion * sheet[top]).norm(), 1e-9);
}

TEST(TpsPriorOptions, OutOfRangeValuesAreNamed) {
  auto expect_named = [](const TpsPriorOptions& options, const std::string& field) {
    try {
      options.Validate();
      ADD_FAILURE() << field << " accepted";
    } catch (const OptionsError& e) {
      EXPECT_NE(std::string(e.what()).find("TpsPriorOptions." + field), std::string::npos)
          << e.what();
    }
  };
  TpsPriorOptions options;
  options.regularisation_m = -0.1;
  expect_named(options, "regularisation_m");
  options = TpsPriorOptions{};
  options.radius_m = 0;
  expect_named(options, "radius_m");
  options = TpsPriorOptions{};
  options.max_control_points = 2;
  expect_named(options, "max_control_points");
  options = TpsPriorOptions{};
  options.max_ray_residual_m = 0;
  expect_named(options, "max_ray_residual_m");
  EXPECT_NO_THROW(TpsPriorOptions{}.Validate());
}

}  // namespace
}  // namespace hair4d
