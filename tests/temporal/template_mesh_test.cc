#include "temporal/template_mesh.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/util/error.h"

namespace hair4d {
namespace {

// A dense grid mesh (0.5 mm) over a curved sheet, like a depth-map mesh.
void DenseSheet(int side, double step_m, double x0, std::vector<Eigen::Vector3d>* vertices,
                std::vector<std::array<int, 3>>* triangles) {
  const int base = static_cast<int>(vertices->size());
  for (int r = 0; r < side; ++r) {
    for (int c = 0; c < side; ++c) {
      const double x = x0 + c * step_m, y = r * step_m;
      vertices->emplace_back(x, y, 0.8 + 0.01 * std::sin(x * 40) * std::cos(y * 30));
    }
  }
  for (int r = 0; r + 1 < side; ++r) {
    for (int c = 0; c + 1 < side; ++c) {
      const int i = base + r * side + c;
      triangles->push_back({i, i + 1, i + side});
      triangles->push_back({i + 1, i + side + 1, i + side});
    }
  }
}

TEST(BuildTemplate, RemeshesADenseSheetToAboutTheTargetEdge) {
  constexpr double kEdge_m = 0.002;
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<int, 3>> triangles;
  DenseSheet(161, 0.0005, 0.0, &vertices, &triangles);  // 8 cm square
  TemplateOptions options;
  options.edge_m = kEdge_m;
  TemplateSummary summary;
  const TemplateMesh mesh = BuildTemplate(vertices, triangles, options, &summary);
  ASSERT_GT(mesh.vertices.size(), 1000u);
  EXPECT_LT(mesh.vertices.size(), vertices.size() / 8);
  EXPECT_NEAR(summary.median_edge_m, kEdge_m, 0.6 * kEdge_m);
  // Every vertex stays on the sheet (within the bump curvature over one cell).
  for (const auto& v : mesh.vertices) {
    EXPECT_NEAR(v.z(), 0.8 + 0.01 * std::sin(v.x() * 40) * std::cos(v.y() * 30), 2e-4);
  }
  for (size_t i = 0; i < mesh.vertex_ids.size(); ++i)
    EXPECT_EQ(mesh.vertex_ids[i], static_cast<int>(i));
  for (const auto& t : mesh.triangles) {
    EXPECT_NE(t[0], t[1]);
    EXPECT_NE(t[1], t[2]);
    EXPECT_NE(t[0], t[2]);
  }
}

TEST(BuildTemplate, DropsSmallComponents) {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<int, 3>> triangles;
  DenseSheet(161, 0.0005, 0.0, &vertices, &triangles);
  const size_t big_only = BuildTemplate(vertices, triangles, TemplateOptions{}).vertices.size();
  DenseSheet(9, 0.0005, 0.2, &vertices, &triangles);  // a 4 mm speck far away
  TemplateSummary summary;
  const TemplateMesh mesh = BuildTemplate(vertices, triangles, TemplateOptions{}, &summary);
  EXPECT_EQ(mesh.vertices.size(), big_only);
  EXPECT_EQ(summary.dropped_components, 1);
}

TEST(TemplateOptions, ValidateNamesTheField) {
  TemplateOptions options;
  options.edge_m = 0;
  try {
    options.Validate();
    FAIL();
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find("edge_m"), std::string::npos);
  }
}

}  // namespace
}  // namespace hair4d
