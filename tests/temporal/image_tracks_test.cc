#include "temporal/image_tracks.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <opencv2/imgproc.hpp>
#include <random>

#include "core/util/error.h"

namespace hair4d {
namespace {

constexpr double kFocal_px = 500.0;
constexpr double kPlaneDepth_m = 1.0;
constexpr double kShiftX_px = 2.5, kShiftY_px = -1.25;  // image motion between the frames

Camera TestCamera() {
  Camera camera;
  camera.name = "cam0";
  camera.width = 320;
  camera.height = 240;
  camera.fx = camera.fy = kFocal_px;
  camera.cx = 159.5;
  camera.cy = 119.5;
  return camera;  // at the origin, looking down +z
}

// A textured plane at z = 1 m seen fronto-parallel, and the same image moved
// by (kShiftX_px, kShiftY_px): the plane slid sideways by shift · z / f.
TrackView SlidingPlane() {
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> grey(0, 255);
  cv::Mat noise(240, 320, CV_8U);
  for (int y = 0; y < noise.rows; ++y) {
    for (int x = 0; x < noise.cols; ++x) noise.at<uint8_t>(y, x) = static_cast<uint8_t>(grey(rng));
  }
  TrackView view;
  view.camera = TestCamera();
  cv::GaussianBlur(noise, view.previous_grey, cv::Size(0, 0), 1.5);
  const cv::Mat shift = (cv::Mat_<double>(2, 3) << 1, 0, kShiftX_px, 0, 1, kShiftY_px);
  cv::warpAffine(view.previous_grey, view.grey, shift, view.previous_grey.size(), cv::INTER_LINEAR,
                 cv::BORDER_REFLECT);
  return view;
}

struct Mesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<int, 3>> triangles;
  void Append(const Mesh& other) {
    const int offset = static_cast<int>(vertices.size());
    vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
    for (const auto& t : other.triangles)
      triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  }
};

// A grid on the plane z = depth, 1 cm apart (5 px at 1 m), triangulated.
Mesh PlaneMesh(double depth_m) {
  constexpr int kCols = 51, kRows = 37;
  Mesh mesh;
  for (int r = 0; r < kRows; ++r) {
    for (int c = 0; c < kCols; ++c)
      mesh.vertices.push_back({-0.25 + 0.01 * c, -0.18 + 0.01 * r, depth_m});
  }
  for (int r = 0; r + 1 < kRows; ++r) {
    for (int c = 0; c + 1 < kCols; ++c) {
      const int i = r * kCols + c;
      mesh.triangles.push_back({i, i + 1, i + kCols});
      mesh.triangles.push_back({i + 1, i + kCols + 1, i + kCols});
    }
  }
  return mesh;
}

double DistanceFromRay(const RayConstraint& ray, const Eigen::Vector3d& point) {
  const Eigen::Vector3d off = point - ray.origin;
  return (off - off.dot(ray.direction) * ray.direction).norm();
}

TEST(TrackVertexRays, RaysPassThroughTheSlidVertices) {
  const TrackView view = SlidingPlane();
  const Mesh plane = PlaneMesh(kPlaneDepth_m);
  const std::vector<Eigen::Vector3d>& vertices = plane.vertices;
  ImageTrackOptions options;
  options.vertex_stride = 1;
  ImageTrackSummary summary;
  const std::vector<RayConstraint> rays =
      TrackVertexRays(vertices, plane.triangles, {view}, options, &summary);
  ASSERT_GT(rays.size(), vertices.size() / 2) << "candidates " << summary.candidates;
  EXPECT_EQ(summary.tracked, static_cast<int>(rays.size()));
  const Eigen::Vector3d slide(kShiftX_px * kPlaneDepth_m / kFocal_px,
                              kShiftY_px * kPlaneDepth_m / kFocal_px, 0.0);
  std::vector<double> moved_error, still_error;
  for (const RayConstraint& ray : rays) {
    moved_error.push_back(DistanceFromRay(ray, vertices[ray.vertex] + slide));
    still_error.push_back(DistanceFromRay(ray, vertices[ray.vertex]));
  }
  std::sort(moved_error.begin(), moved_error.end());
  std::sort(still_error.begin(), still_error.end());
  const double pixel_m = kPlaneDepth_m / kFocal_px;
  EXPECT_LT(moved_error[moved_error.size() / 2], 0.1 * pixel_m);
  EXPECT_LT(moved_error[moved_error.size() * 9 / 10], 0.3 * pixel_m);
  EXPECT_GT(still_error[still_error.size() / 10], 2.0 * pixel_m);  // the rays saw the motion
}

TEST(TrackVertexRays, HiddenOrMaskedVerticesGetNoRay) {
  TrackView view = SlidingPlane();
  // A second sheet 10 cm behind the first, which hides it from the camera.
  Mesh mesh = PlaneMesh(kPlaneDepth_m);
  const size_t front = mesh.vertices.size();
  mesh.Append(PlaneMesh(kPlaneDepth_m + 0.1));
  const std::vector<Eigen::Vector3d>& vertices = mesh.vertices;
  ImageTrackOptions options;
  options.vertex_stride = 1;
  std::vector<RayConstraint> rays = TrackVertexRays(vertices, mesh.triangles, {view}, options);
  ASSERT_FALSE(rays.empty());
  for (const RayConstraint& ray : rays)
    EXPECT_LT(ray.vertex, static_cast<int>(front)) << "hidden vertex tracked";

  // Not hair at t−1 on the left half: nothing is tracked there.
  view.previous_mask = cv::Mat(240, 320, CV_8U, cv::Scalar(255));
  view.previous_mask.colRange(0, 160).setTo(0);
  rays = TrackVertexRays(vertices, mesh.triangles, {view}, options);
  ASSERT_FALSE(rays.empty());
  for (const RayConstraint& ray : rays) EXPECT_GE(vertices[ray.vertex].x(), -0.005);
}

// Three cameras 10 cm apart along x, all looking down +z at the plane, which
// slides by (kShiftX_px, kShiftY_px) pixels' worth; `extra_px` moves one
// camera's frame-t image further in y, as if that view had followed another
// strand. (Across the x baseline: a shift along it only moves the meeting
// point in depth, which no ray test can see.)
// `image` plus noise of `sigma` grey levels, white or blurred by a Gaussian of
// `grain_px` and rescaled to `sigma`.
cv::Mat WithNoise(const cv::Mat& image, double sigma, double grain_px, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  cv::Mat noise(image.size(), CV_32F);
  for (int y = 0; y < noise.rows; ++y) {
    for (int x = 0; x < noise.cols; ++x) noise.at<float>(y, x) = normal(rng);
  }
  if (grain_px > 0) {
    cv::GaussianBlur(noise, noise, cv::Size(0, 0), grain_px);
    cv::Scalar mean, stddev;
    cv::meanStdDev(noise, mean, stddev);
    noise /= stddev[0];
  }
  cv::Mat out;
  image.convertTo(out, CV_32F);
  out += sigma * noise;
  out.convertTo(out, CV_8U);
  return out;
}

TEST(CoarseImageNoise, SeesNoiseCorrelatedOverPixelsMoreThanWhiteNoise) {
  const TrackView view = SlidingPlane();
  const cv::Mat& a = view.previous_grey;
  EXPECT_EQ(CoarseImageNoise(a, a, cv::Mat()), 0.0);
  const double white = CoarseImageNoise(WithNoise(a, 8, 0, 1), WithNoise(a, 8, 0, 2), cv::Mat());
  const double grainy = CoarseImageNoise(WithNoise(a, 8, 3, 1), WithNoise(a, 8, 3, 2), cv::Mat());
  // A 2 px blur keeps 1 / (2 sqrt(pi) 2) = 0.14 of white noise and 3 / sqrt(13) = 0.83
  // of noise blurred by 3 px.
  EXPECT_NEAR(white, 8 * 0.14, 0.4);
  EXPECT_NEAR(grainy, 8 * 0.83, 1.5);
  // Pixels the mask marks as hair do not count: a frame that changes only there is clean
  // (and a change of less than half the other pixels would not count either).
  cv::Mat changed = a.clone(), mask(a.size(), CV_8U, cv::Scalar(0));
  changed(cv::Rect(0, 0, 320, 180)) = 0;
  mask(cv::Rect(0, 0, 320, 180)) = 255;
  EXPECT_EQ(CoarseImageNoise(a, changed, mask), 0.0);
  EXPECT_GT(CoarseImageNoise(a, changed, cv::Mat()), 1.0);
  EXPECT_THROW(CoarseImageNoise(a, cv::Mat(10, 10, CV_8U), cv::Mat()), MismatchError);
}

TEST(TrackVertexRays, AWindowThatGrowsWithGrainyNoiseFollowsTheMotionCloser) {
  // The sliding plane in the middle of the view, marked as hair, before a still
  // background (the rest of the plane's first image), where the noise is measured.
  TrackView view = SlidingPlane();
  const cv::Rect hair(60, 40, 200, 160);
  view.previous_mask = cv::Mat(view.previous_grey.size(), CV_8U, cv::Scalar(0));
  view.previous_mask(hair) = 255;
  cv::Mat still = view.previous_grey.clone();
  view.grey(hair).copyTo(still(hair));
  view.grey = still;
  const Mesh plane = PlaneMesh(kPlaneDepth_m);
  ImageTrackOptions fixed;
  fixed.vertex_stride = 1;
  fixed.max_forward_backward_px = 2.0;
  fixed.window_per_noise_grey = 0;
  ImageTrackOptions growing = fixed;
  growing.window_per_noise_grey = 10.0;
  const Eigen::Vector3d slide(kShiftX_px * kPlaneDepth_m / kFocal_px,
                              kShiftY_px * kPlaneDepth_m / kFocal_px, 0.0);
  auto median_error_px = [&](const TrackView& v, const ImageTrackOptions& o, int* window) {
    ImageTrackSummary summary;
    const auto rays = TrackVertexRays(plane.vertices, plane.triangles, {v}, o, &summary);
    *window = summary.max_window_px;
    std::vector<double> error;
    for (const RayConstraint& ray : rays)
      error.push_back(DistanceFromRay(ray, plane.vertices[ray.vertex] + slide) * kFocal_px);
    std::sort(error.begin(), error.end());
    return error.empty() ? 1e9 : error[error.size() / 2];
  };
  int window = 0;
  // Clean frames: the window stays as it is.
  median_error_px(view, growing, &window);
  EXPECT_EQ(window, 21);
  view.previous_grey = WithNoise(view.previous_grey, 8, 3, 1);
  view.grey = WithNoise(view.grey, 8, 3, 2);
  const double fixed_px = median_error_px(view, fixed, &window);
  EXPECT_EQ(window, 21);
  const double grown_px = median_error_px(view, growing, &window);
  EXPECT_GT(window, 31);
  EXPECT_LT(grown_px, 0.8 * fixed_px) << "fixed " << fixed_px << " px, grown " << grown_px;
}

TEST(TrackWindowPx, GrowsWithTheNoiseAboveTheFloorOddAndCapped) {
  ImageTrackOptions o;  // 21 px up to 2 grey levels, 10 px more per grey level above
  EXPECT_EQ(TrackWindowPx(o, 0.5), 21);
  EXPECT_EQ(TrackWindowPx(o, 2.0), 21);
  EXPECT_EQ(TrackWindowPx(o, 3.0), 31);
  EXPECT_EQ(TrackWindowPx(o, 3.2), 33);  // 33.0
  EXPECT_EQ(TrackWindowPx(o, 3.3), 35);  // 34.0 rounds to the nearer odd size, up
  EXPECT_EQ(TrackWindowPx(o, 20.0), 41);
  o.window_per_noise_grey = 0;
  EXPECT_EQ(TrackWindowPx(o, 20.0), 21);
  o.max_window_px = 40;
  try {
    o.Validate();
    FAIL() << "no error";
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find("max_window_px"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("must be odd"), std::string::npos) << e.what();
  }
  o = ImageTrackOptions();
  o.window_per_noise_grey = -1;
  EXPECT_THROW(o.Validate(), OptionsError);
}

std::vector<TrackView> ThreeViewsOfTheSlidingPlane(int odd_view, double extra_px) {
  constexpr int kPad = 60;
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> grey(0, 255);
  cv::Mat noise(240, 320 + 2 * kPad, CV_8U);
  for (int y = 0; y < noise.rows; ++y) {
    for (int x = 0; x < noise.cols; ++x) noise.at<uint8_t>(y, x) = static_cast<uint8_t>(grey(rng));
  }
  cv::Mat texture;
  cv::GaussianBlur(noise, texture, cv::Size(0, 0), 1.5);
  std::vector<TrackView> views;
  for (int c = 0; c < 3; ++c) {
    TrackView view;
    view.camera = TestCamera();
    view.camera.name = "cam" + std::to_string(c);
    const double x_m = 0.1 * (c - 1);
    view.camera.t = Eigen::Vector3d(-x_m, 0, 0);  // centre at (x_m, 0, 0)
    // Pixel u of this camera sees plane point x_m + (u − cx)/f: the texture
    // column u + x_m·f (one texture pixel = 1/f m at 1 m).
    const int offset = kPad + static_cast<int>(std::lround(x_m * kFocal_px / kPlaneDepth_m));
    view.previous_grey = texture.colRange(offset, offset + 320).clone();
    const double extra = c == odd_view ? extra_px : 0.0;
    const cv::Mat shift = (cv::Mat_<double>(2, 3) << 1, 0, kShiftX_px, 0, 1, kShiftY_px + extra);
    cv::warpAffine(view.previous_grey, view.grey, shift, view.previous_grey.size(),
                   cv::INTER_LINEAR, cv::BORDER_REFLECT);
    views.push_back(view);
  }
  return views;
}

TEST(TrackVertexRays, RaysOfOneVertexThatMissEachOtherAreDropped) {
  const Mesh plane = PlaneMesh(kPlaneDepth_m);
  ImageTrackOptions options;
  options.vertex_stride = 2;
  auto rays_from = [](const std::vector<RayConstraint>& rays, double x_m) {
    return std::count_if(rays.begin(), rays.end(), [&](const RayConstraint& r) {
      return std::abs(r.origin.x() - x_m) < 1e-9;
    });
  };
  // All three views agree: (almost) nothing is dropped.
  ImageTrackSummary summary;
  std::vector<RayConstraint> rays = TrackVertexRays(
      plane.vertices, plane.triangles, ThreeViewsOfTheSlidingPlane(-1, 0.0), options, &summary);
  ASSERT_GT(summary.tracked, 300);
  EXPECT_LT(summary.inconsistent, summary.tracked / 50);
  // The right-hand view's frame t is 3 px off: its rays leave wherever a
  // second view sees the vertex, the other two views' rays stay.
  rays = TrackVertexRays(plane.vertices, plane.triangles, ThreeViewsOfTheSlidingPlane(2, 3.0),
                         options, &summary);
  const long left = rays_from(rays, -0.1), middle = rays_from(rays, 0.0),
             right = rays_from(rays, 0.1);
  EXPECT_GT(left, 100);
  EXPECT_GT(middle, 100);
  EXPECT_GT(summary.inconsistent, 100);
  // Right-hand rays survive only where no other view tracks the vertex.
  std::vector<int> seen_by_others(plane.vertices.size(), 0);
  for (const RayConstraint& r : rays) {
    if (std::abs(r.origin.x() - 0.1) > 1e-9) seen_by_others[r.vertex] = 1;
  }
  for (const RayConstraint& r : rays) {
    if (std::abs(r.origin.x() - 0.1) < 1e-9) {
      EXPECT_EQ(seen_by_others[r.vertex], 0) << "vertex " << r.vertex;
    }
  }
  // Without the check the 3 px view keeps its rays.
  options.max_multiview_px = 0;
  rays = TrackVertexRays(plane.vertices, plane.triangles, ThreeViewsOfTheSlidingPlane(2, 3.0),
                         options, &summary);
  EXPECT_EQ(summary.inconsistent, 0);
  EXPECT_GT(rays_from(rays, 0.1), right + 100);
}

TEST(TrackVertexRays, WrongImagesAndOptionsAreNamed) {
  TrackView view = SlidingPlane();
  view.grey = cv::Mat(100, 100, CV_8U, cv::Scalar(0));
  try {
    const Mesh plane = PlaneMesh(1.0);
    TrackVertexRays(plane.vertices, plane.triangles, {view}, ImageTrackOptions{});
    FAIL() << "expected MismatchError";
  } catch (const MismatchError& e) {
    EXPECT_NE(std::string(e.what()).find("cam0"), std::string::npos) << e.what();
  }
  ImageTrackOptions options;
  options.window_px = 20;
  try {
    options.Validate();
    FAIL() << "expected OptionsError";
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find("window_px"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hair4d
