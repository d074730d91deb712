#include "temporal/image_tracks.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>
#include <optional>

#include "core/util/error.h"

namespace hair4d {
namespace {

void Require(bool ok, const std::string& field, double value, const std::string& rule) {
  RequireOption(ok, "ImageTrackOptions", field, value, rule);
}

void CheckImage(const cv::Mat& image, const Camera& camera, const std::string& what) {
  if (image.type() != CV_8U || image.cols != camera.width || image.rows != camera.height) {
    throw MismatchError("image tracks, view " + camera.name,
                        what + " must be CV_8U of " + std::to_string(camera.width) + "x" +
                            std::to_string(camera.height) + " (got type " +
                            std::to_string(image.type()) + ", " + std::to_string(image.cols) + "x" +
                            std::to_string(image.rows) + ")");
  }
}

// Pixel of every vertex in `camera` and whether the camera sees it there:
// inside the image, `margin_px` from the border, front-most against the
// mesh's own triangles (z-buffer) and, when `mask` is given, on hair.
struct Visibility {
  std::vector<Eigen::Vector2d> pixel;
  std::vector<uint8_t> visible;
};

Visibility SeenVertices(const std::vector<Eigen::Vector3d>& vertices,
                        const std::vector<std::array<int, 3>>& triangles, const Camera& camera,
                        const cv::Mat& mask, const ImageTrackOptions& options) {
  // Project every vertex, then rasterise the triangles into a z-buffer of
  // cells (depth interpolated in the image, nearest kept).
  const int cell = options.zbuffer_cell_px;
  const int cells_x = (camera.width + cell - 1) / cell, cells_y = (camera.height + cell - 1) / cell;
  std::vector<float> nearest(static_cast<size_t>(cells_x) * cells_y,
                             std::numeric_limits<float>::infinity());
  std::vector<Eigen::Vector2d> pixel(vertices.size());
  std::vector<double> depth(vertices.size(), -1.0);
  for (size_t v = 0; v < vertices.size(); ++v) {
    const Eigen::Vector3d in_cam = camera.CamFromWorld(vertices[v]);
    if (in_cam.z() <= 1e-6) continue;
    pixel[v] = camera.ProjectCam(in_cam);
    depth[v] = in_cam.z();
  }
  // Cell (i, j) covers pixels [i·cell − 0.5, (i+1)·cell − 0.5); its centre:
  auto centre_of = [&](int i) { return (i + 0.5) * cell - 0.5; };
  const int n = static_cast<int>(vertices.size());
  for (const auto& t : triangles) {
    if (t[0] < 0 || t[1] < 0 || t[2] < 0 || t[0] >= n || t[1] >= n || t[2] >= n) continue;
    if (depth[t[0]] < 0 || depth[t[1]] < 0 || depth[t[2]] < 0) continue;
    const Eigen::Vector2d &a = pixel[t[0]], &b = pixel[t[1]], &c = pixel[t[2]];
    const double area = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
    if (std::abs(area) < 1e-12) continue;
    const double lo_x = std::min({a.x(), b.x(), c.x()}), hi_x = std::max({a.x(), b.x(), c.x()});
    const double lo_y = std::min({a.y(), b.y(), c.y()}), hi_y = std::max({a.y(), b.y(), c.y()});
    const int i0 = std::max(0, static_cast<int>(std::floor((lo_x + 0.5) / cell)));
    const int i1 = std::min(cells_x - 1, static_cast<int>(std::floor((hi_x + 0.5) / cell)));
    const int j0 = std::max(0, static_cast<int>(std::floor((lo_y + 0.5) / cell)));
    const int j1 = std::min(cells_y - 1, static_cast<int>(std::floor((hi_y + 0.5) / cell)));
    for (int j = j0; j <= j1; ++j) {
      for (int i = i0; i <= i1; ++i) {
        const Eigen::Vector2d p(centre_of(i), centre_of(j));
        const double wb = ((p - a).x() * (c - a).y() - (p - a).y() * (c - a).x()) / area;
        const double wc = ((b - a).x() * (p - a).y() - (b - a).y() * (p - a).x()) / area;
        const double wa = 1.0 - wb - wc;
        if (wa < 0 || wb < 0 || wc < 0) continue;
        float& z = nearest[static_cast<size_t>(j) * cells_x + i];
        z = std::min(z, static_cast<float>(wa * depth[t[0]] + wb * depth[t[1]] + wc * depth[t[2]]));
      }
    }
  }
  // A vertex is compared with the nearest surface over the cells around it
  // (its own triangles may miss its cell's centre).
  auto front_depth = [&](const Eigen::Vector2d& p) {
    const int ci = std::clamp(static_cast<int>(std::floor((p.x() + 0.5) / cell)), 0, cells_x - 1);
    const int cj = std::clamp(static_cast<int>(std::floor((p.y() + 0.5) / cell)), 0, cells_y - 1);
    float z = std::numeric_limits<float>::infinity();
    for (int j = std::max(0, cj - 1); j <= std::min(cells_y - 1, cj + 1); ++j) {
      for (int i = std::max(0, ci - 1); i <= std::min(cells_x - 1, ci + 1); ++i) {
        z = std::min(z, nearest[static_cast<size_t>(j) * cells_x + i]);
      }
    }
    return z;
  };

  Visibility out;
  out.pixel = std::move(pixel);
  out.visible.assign(vertices.size(), 0);
  for (size_t v = 0; v < vertices.size(); ++v) {
    if (depth[v] < 0 || !camera.InImage(out.pixel[v], options.margin_px)) continue;
    const float front = front_depth(out.pixel[v]);
    if (std::isfinite(front) && depth[v] > front + options.visibility_tolerance_m) continue;
    if (!mask.empty() && mask.at<uint8_t>(static_cast<int>(std::lround(out.pixel[v].y())),
                                          static_cast<int>(std::lround(out.pixel[v].x()))) == 0) {
      continue;
    }
    out.visible[v] = 1;
  }
  return out;
}

// A ray with the view and the pixel it came from.
struct TrackedRay {
  RayConstraint ray;
  int view = 0;
  Eigen::Vector2d pixel;
};

// Rays of view `view_index`; appends to `out`.
void TrackOneView(const std::vector<Eigen::Vector3d>& vertices,
                  const std::vector<std::array<int, 3>>& triangles,
                  const std::vector<Eigen::Vector3d>* key_vertices, const TrackView& view,
                  int view_index, const ImageTrackOptions& options, std::vector<TrackedRay>* out,
                  ImageTrackSummary* summary) {
  const Camera& camera = view.camera;
  CheckImage(view.previous_grey, camera, "previous image");
  CheckImage(view.grey, camera, "image");
  if (!view.previous_mask.empty()) CheckImage(view.previous_mask, camera, "previous mask");
  const bool anchored =
      key_vertices != nullptr && !view.key_grey.empty() && key_vertices->size() == vertices.size();
  if (anchored) CheckImage(view.key_grey, camera, "key-frame image");
  if (anchored && !view.key_mask.empty()) CheckImage(view.key_mask, camera, "key-frame mask");

  const Visibility seen = SeenVertices(vertices, triangles, camera, view.previous_mask, options);
  Visibility key_seen;
  if (anchored) key_seen = SeenVertices(*key_vertices, triangles, camera, view.key_mask, options);
  std::vector<int> ids;
  std::vector<cv::Point2f> start;
  for (size_t v = 0; v < vertices.size(); v += options.vertex_stride) {
    if (!camera.InImage(seen.pixel[v], options.margin_px)) continue;
    ++summary->candidates;
    if (!seen.visible[v]) continue;
    ++summary->visible;
    ids.push_back(static_cast<int>(v));
    start.emplace_back(static_cast<float>(seen.pixel[v].x()),
                       static_cast<float>(seen.pixel[v].y()));
  }
  if (start.empty()) return;

  const double noise = options.window_per_noise_grey > 0
                           ? CoarseImageNoise(view.previous_grey, view.grey, view.previous_mask)
                           : 0.0;
  const int window_px = TrackWindowPx(options, noise);
  summary->max_noise_grey = std::max(summary->max_noise_grey, noise);
  summary->max_window_px = std::max(summary->max_window_px, window_px);
  const cv::Size window(window_px, window_px);
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01);
  std::vector<cv::Point2f> forward, back;
  std::vector<uint8_t> forward_ok, back_ok;
  std::vector<float> error;
  cv::calcOpticalFlowPyrLK(view.previous_grey, view.grey, start, forward, forward_ok, error, window,
                           options.pyramid_levels, criteria);
  cv::calcOpticalFlowPyrLK(view.grey, view.previous_grey, forward, back, back_ok, error, window,
                           options.pyramid_levels, criteria);
  const double max_fb2 = options.max_forward_backward_px * options.max_forward_backward_px;
  std::vector<uint8_t> ok(start.size(), 0);
  for (size_t i = 0; i < start.size(); ++i) {
    if (!forward_ok[i] || !back_ok[i]) continue;
    const cv::Point2f d = back[i] - start[i];
    ok[i] = d.x * d.x + d.y * d.y <= max_fb2 ? 1 : 0;
  }

  // Drift: re-track each chained result from the key-frame image, started at
  // the chained estimate (Matthews, Ishikawa, Baker, "The Template Update
  // Problem", PAMI 2004): frame-to-frame errors then do not add up over the
  // sequence. Kept where it agrees with the chained track.
  if (anchored) {
    std::vector<int> which;
    std::vector<cv::Point2f> from, guess;
    for (size_t i = 0; i < start.size(); ++i) {
      if (!ok[i] || !key_seen.visible[ids[i]]) continue;
      which.push_back(static_cast<int>(i));
      from.emplace_back(static_cast<float>(key_seen.pixel[ids[i]].x()),
                        static_cast<float>(key_seen.pixel[ids[i]].y()));
      guess.push_back(forward[i]);
    }
    if (!from.empty()) {
      std::vector<uint8_t> key_ok, key_back_ok;
      cv::calcOpticalFlowPyrLK(view.key_grey, view.grey, from, guess, key_ok, error, window,
                               options.pyramid_levels, criteria, cv::OPTFLOW_USE_INITIAL_FLOW);
      // The re-track must also hold up backwards (t to the key frame), or a
      // patch that changed its look since the key frame could pull it away.
      std::vector<cv::Point2f> key_back = from;
      cv::calcOpticalFlowPyrLK(view.grey, view.key_grey, guess, key_back, key_back_ok, error,
                               window, options.pyramid_levels, criteria,
                               cv::OPTFLOW_USE_INITIAL_FLOW);
      const double max_d2 = options.max_key_disagreement_px * options.max_key_disagreement_px;
      for (size_t k = 0; k < which.size(); ++k) {
        const cv::Point2f d = guess[k] - forward[which[k]];
        const cv::Point2f fb = key_back[k] - from[k];
        if (key_ok[k] && key_back_ok[k] && fb.x * fb.x + fb.y * fb.y <= max_fb2 &&
            d.x * d.x + d.y * d.y <= max_d2) {
          forward[which[k]] = guess[k];
          ++summary->anchored;
        }
      }
    }
  }

  const Eigen::Vector3d centre = camera.Center();
  for (size_t i = 0; i < start.size(); ++i) {
    if (!ok[i]) continue;
    const Eigen::Vector2d landed(forward[i].x, forward[i].y);
    if (!camera.InImage(landed)) continue;
    const Eigen::Vector2d xy = camera.Normalize(landed);
    TrackedRay tracked;
    tracked.ray.vertex = ids[i];
    tracked.ray.origin = centre;
    tracked.ray.direction =
        (camera.R.transpose() * Eigen::Vector3d(xy.x(), xy.y(), 1.0)).normalized();
    tracked.view = view_index;
    tracked.pixel = landed;
    out->push_back(tracked);
  }
}

// The point nearest to the rays (least squares over their perpendicular
// distances); nullopt when they are close to parallel.
std::optional<Eigen::Vector3d> Triangulate(const std::vector<const TrackedRay*>& rays) {
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const TrackedRay* r : rays) {
    const Eigen::Matrix3d across =
        Eigen::Matrix3d::Identity() - r->ray.direction * r->ray.direction.transpose();
    a += across;
    b += across * r->ray.origin;
  }
  // Two rays 1.5 degrees apart give a smallest eigenvalue of about 3e-4.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(a);
  if (eigen.eigenvalues()[0] < 1e-4 * static_cast<double>(rays.size())) return std::nullopt;
  return a.ldlt().solve(b);
}

// Multi-view consistency: the rays of one vertex from different views must
// meet. Where they do not (one view followed another strand or layer), the
// worst ray is dropped until the rest reproject within `max_px`; of two rays
// that disagree neither can be trusted, so both go. A vertex that one view
// tracks keeps its ray. Returns the kept rays; counts the dropped ones.
std::vector<RayConstraint> ConsistentRays(std::vector<TrackedRay> rays,
                                          const std::vector<TrackView>& views, double max_px,
                                          int* dropped) {
  std::stable_sort(rays.begin(), rays.end(), [](const TrackedRay& a, const TrackedRay& b) {
    return a.ray.vertex < b.ray.vertex;
  });
  std::vector<RayConstraint> out;
  out.reserve(rays.size());
  for (size_t begin = 0; begin < rays.size();) {
    size_t end = begin;
    while (end < rays.size() && rays[end].ray.vertex == rays[begin].ray.vertex) ++end;
    std::vector<const TrackedRay*> group;
    for (size_t i = begin; i < end; ++i) group.push_back(&rays[i]);
    while (max_px > 0 && group.size() >= 2) {
      const std::optional<Eigen::Vector3d> point = Triangulate(group);
      if (!point) break;  // too close to parallel to tell
      size_t worst = 0;
      double worst_px = -1;
      for (size_t k = 0; k < group.size(); ++k) {
        const Camera& camera = views[group[k]->view].camera;
        const Eigen::Vector3d in_cam = camera.CamFromWorld(*point);
        const double px = in_cam.z() > 1e-6 ? (camera.ProjectCam(in_cam) - group[k]->pixel).norm()
                                            : std::numeric_limits<double>::infinity();
        if (px > worst_px) {
          worst_px = px;
          worst = k;
        }
      }
      if (worst_px <= max_px) break;
      if (group.size() == 2) {
        group.clear();
      } else {
        group.erase(group.begin() + static_cast<long>(worst));
      }
    }
    *dropped += static_cast<int>((end - begin) - group.size());
    for (const TrackedRay* r : group) out.push_back(r->ray);
    begin = end;
  }
  return out;
}

}  // namespace

double CoarseImageNoise(const cv::Mat& previous, const cv::Mat& current, const cv::Mat& mask) {
  if (previous.size() != current.size() || previous.type() != CV_8U || current.type() != CV_8U ||
      (!mask.empty() && mask.size() != previous.size())) {
    throw MismatchError("image noise", "the two frames (and the mask) must be CV_8U of one size");
  }
  cv::Mat difference;
  cv::subtract(current, previous, difference, cv::noArray(), CV_32F);
  cv::GaussianBlur(difference, difference, cv::Size(13, 13), 2.0, 2.0, cv::BORDER_REFLECT);
  std::vector<float> magnitude;
  magnitude.reserve(difference.total() / 4);
  for (int y = 0; y < difference.rows; y += 2) {
    const float* row = difference.ptr<float>(y);
    const uint8_t* hair = mask.empty() ? nullptr : mask.ptr<uint8_t>(y);
    for (int x = 0; x < difference.cols; x += 2) {
      if (hair == nullptr || hair[x] == 0) magnitude.push_back(std::fabs(row[x]));
    }
  }
  if (magnitude.empty()) return 0.0;
  auto middle = magnitude.begin() + static_cast<long>(magnitude.size() / 2);
  std::nth_element(magnitude.begin(), middle, magnitude.end());
  return 1.4826 * static_cast<double>(*middle) / std::sqrt(2.0);
}

int TrackWindowPx(const ImageTrackOptions& options, double noise_grey) {
  const double grown =
      options.window_px +
      options.window_per_noise_grey * std::max(0.0, noise_grey - options.window_noise_floor_grey);
  const int odd =
      options.window_px + 2 * static_cast<int>(std::lround((grown - options.window_px) / 2.0));
  return std::min(odd, options.max_window_px);  // Validate: max_window_px >= window_px
}

void ImageTrackOptions::Validate() const {
  Require(vertex_stride >= 1 && vertex_stride <= 64, "vertex_stride", vertex_stride,
          "must be in [1, 64]");
  Require(window_px >= 5 && window_px <= 63 && window_px % 2 == 1, "window_px", window_px,
          "must be odd and in [5, 63]");
  Require(pyramid_levels >= 0 && pyramid_levels <= 6, "pyramid_levels", pyramid_levels,
          "must be in [0, 6]");
  Require(max_forward_backward_px > 0, "max_forward_backward_px", max_forward_backward_px,
          "must be > 0");
  Require(visibility_tolerance_m > 0, "visibility_tolerance_m", visibility_tolerance_m,
          "must be > 0");
  Require(zbuffer_cell_px >= 1 && zbuffer_cell_px <= 16, "zbuffer_cell_px", zbuffer_cell_px,
          "must be in [1, 16]");
  Require(margin_px >= 0 && margin_px <= 100, "margin_px", margin_px, "must be in [0, 100]");
  Require(max_multiview_px >= 0, "max_multiview_px", max_multiview_px, "must be >= 0");
  Require(max_key_disagreement_px > 0, "max_key_disagreement_px", max_key_disagreement_px,
          "must be > 0");
  Require(window_per_noise_grey >= 0, "window_per_noise_grey", window_per_noise_grey,
          "must be >= 0");
  Require(window_noise_floor_grey >= 0, "window_noise_floor_grey", window_noise_floor_grey,
          "must be >= 0");
  Require(max_window_px >= window_px && max_window_px <= 63 && max_window_px % 2 == 1,
          "max_window_px", max_window_px, "must be odd and in [window_px, 63]");
}

std::vector<RayConstraint> TrackVertexRays(const std::vector<Eigen::Vector3d>& vertices,
                                           const std::vector<std::array<int, 3>>& triangles,
                                           const std::vector<TrackView>& views,
                                           const ImageTrackOptions& options,
                                           ImageTrackSummary* summary,
                                           const std::vector<Eigen::Vector3d>* key_vertices) {
  options.Validate();
  ImageTrackSummary local;
  std::vector<TrackedRay> tracked;
  for (size_t i = 0; i < views.size(); ++i) {
    TrackOneView(vertices, triangles, key_vertices, views[i], static_cast<int>(i), options,
                 &tracked, &local);
  }
  std::vector<RayConstraint> rays =
      ConsistentRays(std::move(tracked), views, options.max_multiview_px, &local.inconsistent);
  local.tracked = static_cast<int>(rays.size());
  if (summary != nullptr) *summary = local;
  return rays;
}

}  // namespace hair4d
