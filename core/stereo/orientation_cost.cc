#include "core/stereo/orientation_cost.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <opencv2/core.hpp>
#include <optional>
#include <sstream>
#include <string>

#include "core/stereo/internal/sweep_geometry.h"
#include "core/stereo/label_range.h"
#include "core/util/error.h"
#include "core/util/parallel_for.h"

namespace hair4d {
namespace {

using internal::NearestPixel;
using internal::SweepView;

void Require(bool ok, const std::string& field, double value, const std::string& rule) {
  RequireOption(ok, "OrientationCostOptions", field, value, rule);
}

// Bilinear (re, im) of a level at (x, y), coordinates clamped to the level.
inline void SampleClamped(const OrientationField& level, float x, float y, float* re, float* im) {
  const int w = level.width(), h = level.height();
  x = std::clamp(x, 0.0f, static_cast<float>(w - 1));
  y = std::clamp(y, 0.0f, static_cast<float>(h - 1));
  const int x0 = std::min(static_cast<int>(x), std::max(w - 2, 0));
  const int y0 = std::min(static_cast<int>(y), std::max(h - 2, 0));
  const int x1 = std::min(x0 + 1, w - 1), y1 = std::min(y0 + 1, h - 1);
  const float fx = x - x0, fy = y - y0;
  const float* re0 = level.re.ptr<float>(y0);
  const float* re1 = level.re.ptr<float>(y1);
  const float* im0 = level.im.ptr<float>(y0);
  const float* im1 = level.im.ptr<float>(y1);
  const float top_re = re0[x0] + fx * (re0[x1] - re0[x0]);
  const float bottom_re = re1[x0] + fx * (re1[x1] - re1[x0]);
  const float top_im = im0[x0] + fx * (im0[x1] - im0[x0]);
  const float bottom_im = im1[x0] + fx * (im1[x1] - im1[x0]);
  *re = top_re + fy * (bottom_re - top_re);
  *im = top_im + fy * (bottom_im - top_im);
}

// Image angle of the projection of a small 3D step from `point` along `direction`.
std::optional<double> ProjectedAngle(const Camera& camera, const Eigen::Vector3d& point,
                                     const Eigen::Vector3d& direction) {
  const double step_m = 1e-4 * std::max(1e-3, (point - camera.Center()).norm());
  const auto a = camera.Project(point - step_m * direction);
  const auto b = camera.Project(point + step_m * direction);
  if (!a || !b) return std::nullopt;
  const Eigen::Vector2d d = *b - *a;
  return std::atan2(d.y(), d.x());
}

}  // namespace

void OrientationCostOptions::Validate() const {
  Require(!level_weights.empty() && level_weights.size() <= 8, "level_weights",
          static_cast<double>(level_weights.size()), "needs 1 to 8 entries");
  double sum = 0;
  for (size_t l = 0; l < level_weights.size(); ++l) {
    Require(level_weights[l] >= 0, "level_weights[" + std::to_string(l) + "]", level_weights[l],
            "must be >= 0");
    sum += level_weights[l];
  }
  Require(sum > 0, "level_weights", sum, "must sum to > 0");
  Require(truncation > 0 && truncation <= 2, "truncation", truncation, "must be in (0, 2]");
  Require(axis_angle_sigma_rad > 0 && axis_angle_sigma_rad <= M_PI, "axis_angle_sigma_rad",
          axis_angle_sigma_rad, "must be in (0, pi]");
  Require(epipolar_eta >= 0 && epipolar_eta <= 10, "epipolar_eta", epipolar_eta,
          "must be in [0, 10]");
  Require(views_kept >= 1 && views_kept <= 16, "views_kept", views_kept, "must be in [1, 16]");
  Require(num_threads >= 1 && num_threads <= 64, "num_threads", num_threads, "must be in [1, 64]");
}

double OpticalAxisAngle(const Camera& a, const Camera& b) {
  const double c = std::clamp(a.OpticalAxis().dot(b.OpticalAxis()), -1.0, 1.0);
  return std::acos(c);
}

double CameraRoll(const Camera& reference, const Camera& other, double depth_m) {
  const Eigen::Vector3d point =
      reference.BackProject(Eigen::Vector2d(reference.cx, reference.cy), depth_m);
  std::complex<double> sum(0, 0);
  for (int axis = 0; axis < 2; ++axis) {
    // Reference image axis x (θ = 0) or y (θ = π/2) as a world direction.
    const Eigen::Vector3d direction = reference.R.row(axis).transpose();
    const double theta_ref = axis == 0 ? 0.0 : M_PI / 2;
    std::optional<double> theta_other = ProjectedAngle(other, point, direction);
    if (!theta_other) {
      // The point is not in front of `other`: use the rotation between the image planes.
      const Eigen::Vector3d in_other = other.R * direction;
      theta_other = std::atan2(in_other.y(), in_other.x());
    }
    sum += std::polar(1.0, 2 * (*theta_other - theta_ref));
  }
  double roll = 0.5 * std::arg(sum);  // (−π/2, π/2]
  if (roll <= -M_PI / 2) roll += M_PI;
  return roll;
}

PairOrientationCost::PairOrientationCost(const Camera& reference,
                                         const OrientationPyramid& reference_pyramid,
                                         const Camera& view, const OrientationPyramid& view_pyramid,
                                         const OrientationCostOptions& options)
    : reference_(&reference),
      reference_pyramid_(&reference_pyramid),
      view_(&view),
      view_pyramid_(&view_pyramid),
      options_(options) {
  options.Validate();
  const int num_levels = static_cast<int>(options.level_weights.size());
  const std::pair<const Camera*, const OrientationPyramid*> sides[] = {
      {&reference, &reference_pyramid}, {&view, &view_pyramid}};
  for (const auto& [camera, pyramid] : sides) {
    if (pyramid->num_levels() < num_levels || pyramid->levels[0].width() != camera->width ||
        pyramid->levels[0].height() != camera->height) {
      throw MismatchError("orientation pyramid of '" + camera->name + "'",
                          "needs " + std::to_string(num_levels) + " levels with level 0 of " +
                              std::to_string(camera->width) + "x" + std::to_string(camera->height) +
                              ", has " + std::to_string(pyramid->num_levels()) + " levels");
    }
  }
  double sum = 0;
  for (double w : options.level_weights) sum += w;
  for (double w : options.level_weights) level_weight_.push_back(w / sum);
}

std::optional<double> PairOrientationCost::Cost(const Eigen::Vector2d& pixel,
                                                double depth_m) const {
  const Camera& ref = *reference_;
  const Camera& view = *view_;
  const Eigen::Vector3d point = ref.BackProject(pixel, depth_m);
  const Eigen::Vector3d in_view = view.CamFromWorld(point);
  if (!(in_view.z() > 1e-9)) return std::nullopt;
  const Eigen::Vector2d sample = view.ProjectCam(in_view);
  if (!(sample.x() >= -0.5 && sample.y() >= -0.5 && sample.x() < view.width - 0.5 &&
        sample.y() < view.height - 0.5)) {
    return std::nullopt;
  }
  const cv::Mat& view_mask = view_pyramid_->levels[0].mask;
  if (!view_mask.at<uchar>(NearestPixel(sample.y()), NearestPixel(sample.x()))) return std::nullopt;

  // ρ: plane-induced Jacobian at the point, or the pair's roll at this depth.
  const int px = std::clamp(NearestPixel(pixel.x()), 0, ref.width - 1);
  const int py = std::clamp(NearestPixel(pixel.y()), 0, ref.height - 1);
  const double theta = reference_pyramid_->levels[0].theta.at<float>(py, px);
  std::complex<double> rho(1, 0);
  bool have_rho = false;
  if (options_.plane_jacobian) {
    const Eigen::Vector3d tangent =
        view.R * ref.R.transpose() *
        Eigen::Vector3d(std::cos(theta) / ref.fx, std::sin(theta) / ref.fy, 0.0);
    const double jx = view.fx * (tangent.x() * in_view.z() - in_view.x() * tangent.z());
    const double jy = view.fy * (tangent.y() * in_view.z() - in_view.y() * tangent.z());
    if (jx * jx + jy * jy > 0) {
      rho = std::polar(1.0, 2 * theta) * std::conj(std::polar(1.0, 2 * std::atan2(jy, jx)));
      have_rho = true;
    }
  }
  if (!have_rho) {
    const double roll = options_.roll_compensation ? CameraRoll(ref, view, depth_m) : 0.0;
    rho = std::polar(1.0, -2 * roll);
  }

  double cost = 0;
  for (size_t l = 0; l < level_weight_.size(); ++l) {
    if (level_weight_[l] == 0) continue;
    const float scale = 1.0f / static_cast<float>(1 << l);
    float ref_re, ref_im, re, im;
    SampleClamped(reference_pyramid_->levels[l], static_cast<float>(pixel.x()) * scale,
                  static_cast<float>(pixel.y()) * scale, &ref_re, &ref_im);
    SampleClamped(view_pyramid_->levels[l], static_cast<float>(sample.x()) * scale,
                  static_cast<float>(sample.y()) * scale, &re, &im);
    const std::complex<double> difference =
        std::complex<double>(ref_re, ref_im) - rho * std::complex<double>(re, im);
    cost += level_weight_[l] * std::min(std::abs(difference), options_.truncation);
  }
  return cost;
}

MatchingCost ComputeOrientationCost(const std::vector<Camera>& cameras,
                                    const std::vector<OrientationPyramid>& pyramids, int reference,
                                    const DepthLabels& labels,
                                    const OrientationCostOptions& options, const LabelBand& band) {
  options.Validate();
  const int num_cameras = static_cast<int>(cameras.size());
  if (pyramids.size() != cameras.size()) {
    throw MismatchError("orientation cost", std::to_string(pyramids.size()) + " pyramids for " +
                                                std::to_string(cameras.size()) + " cameras");
  }
  const std::vector<int> adjacent = AdjacentViews(num_cameras, reference, options.adjacent_views);
  const int num_levels = static_cast<int>(options.level_weights.size());
  for (int i = 0; i < num_cameras; ++i) {
    const OrientationPyramid& pyramid = pyramids[i];
    if (pyramid.num_levels() < num_levels || pyramid.levels[0].width() != cameras[i].width ||
        pyramid.levels[0].height() != cameras[i].height) {
      throw MismatchError("orientation pyramid " + std::to_string(i),
                          "needs " + std::to_string(num_levels) + " levels with level 0 of " +
                              std::to_string(cameras[i].width) + "x" +
                              std::to_string(cameras[i].height) + ", has " +
                              std::to_string(pyramid.num_levels()) + " levels");
    }
  }
  if (labels.count < 1 || !(labels.depth_min_m > 0)) {
    throw MismatchError("depth labels", "need count >= 1 and depth_min_m > 0");
  }

  const Camera& ref = cameras[reference];
  const OrientationPyramid& ref_pyramid = pyramids[reference];
  const int width = ref.width, height = ref.height;
  const int num_views = static_cast<int>(adjacent.size());
  const int views_kept = std::min(options.views_kept, num_views);
  const float truncation = static_cast<float>(options.truncation);

  // Level weights normalised to sum 1 (levels with weight 0 are skipped).
  double weight_sum = 0;
  for (double w : options.level_weights) weight_sum += w;
  std::vector<float> level_weight(num_levels);
  for (int l = 0; l < num_levels; ++l) {
    level_weight[l] = static_cast<float>(options.level_weights[l] / weight_sum);
  }

  // Per pair: geometry, roll ρ_rj = e^{−2iψ}, axis-angle weight, epipole in r.
  const double mid_depth_m = labels.Depth(0.5 * (labels.count - 1));
  std::vector<SweepView> views;
  std::vector<float> rho_re(num_views), rho_im(num_views), axis_weight(num_views);
  std::vector<Eigen::Vector3d> epipole(num_views);
  for (int v = 0; v < num_views; ++v) {
    const Camera& cam = cameras[adjacent[v]];
    views.emplace_back(ref, cam);
    const double roll = options.roll_compensation ? CameraRoll(ref, cam, mid_depth_m) : 0.0;
    rho_re[v] = static_cast<float>(std::cos(-2 * roll));
    rho_im[v] = static_cast<float>(std::sin(-2 * roll));
    const double alpha = OpticalAxisAngle(ref, cam);
    axis_weight[v] = static_cast<float>(std::exp(
        -alpha * alpha / (2 * options.axis_angle_sigma_rad * options.axis_angle_sigma_rad)));
    epipole[v] = ref.K() * ref.CamFromWorld(cam.Center());  // homogeneous pixel
  }

  // Reference field of each level sampled at the level-0 pixels (p / 2^l).
  std::vector<cv::Mat> ref_re(num_levels), ref_im(num_levels);
  for (int l = 0; l < num_levels; ++l) {
    if (l == 0) {
      ref_re[0] = ref_pyramid.levels[0].re;
      ref_im[0] = ref_pyramid.levels[0].im;
      continue;
    }
    ref_re[l].create(height, width, CV_32F);
    ref_im[l].create(height, width, CV_32F);
    const float scale = 1.0f / static_cast<float>(1 << l);
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {
        SampleClamped(ref_pyramid.levels[l], x * scale, y * scale, &ref_re[l].at<float>(y, x),
                      &ref_im[l].at<float>(y, x));
      }
    }
  }

  const LabelBand int_band = IntegerBand(band, width, height);
  const cv::Mat& band_lo = int_band.lo;  // CV_32S, or empty for the full range
  const cv::Mat& band_hi = int_band.hi;

  MatchingCost result;
  result.volume = CostVolume(width, height, labels.count, band.empty() ? 0.0f : truncation);
  result.valid = ref_pyramid.levels[0].mask.clone();
  const cv::Mat& ref_mask = result.valid;
  const cv::Mat& ref_theta = ref_pyramid.levels[0].theta;
  const size_t slice = result.volume.slice_size();
  float* cost_data = result.volume.data();
  std::vector<float> inverse_depth(labels.count);
  for (int k = 0; k < labels.count; ++k)
    inverse_depth[k] = static_cast<float>(1.0 / labels.Depth(k));

  // Interleaved (re, im) of every adjacent view and level, for one fetch per corner.
  std::vector<std::vector<cv::Mat>> fields(num_views, std::vector<cv::Mat>(num_levels));
  for (int v = 0; v < num_views; ++v) {
    for (int l = 0; l < num_levels; ++l) {
      const OrientationField& level = pyramids[adjacent[v]].levels[l];
      cv::merge(std::vector<cv::Mat>{level.re, level.im}, fields[v][l]);
    }
  }

  // Rows interleave over the workers (the mask's rows differ in cost).
  auto worker = [&](const WorkerShare& rows) {
    // Row buffers over the row's mask pixels i (columns[i]); per view v at [v * width + i].
    std::vector<int> columns(width);
    std::vector<float> dir_x(static_cast<size_t>(num_views) * width), dir_y(dir_x.size()),
        dir_z(dir_x.size()), pair_weight(dir_x.size()), view_cost(dir_x.size());
    std::vector<float> px(width), py(width), inside(width), sum(width);
    // Plane Jacobian: per view v the reference tangent in camera v, [v * width + i];
    // per pixel e^{2iθ_r}; per (k, v) the rotation ρ of each pixel.
    std::vector<float> tan_x(options.plane_jacobian ? dir_x.size() : 0), tan_y(tan_x.size()),
        tan_z(tan_x.size());
    std::vector<float> ref_c2(width), ref_s2(width), rot_re(width), rot_im(width);
    std::vector<float> ref_values(static_cast<size_t>(num_levels) * 2 * width);
    std::vector<float> costs(num_views), weights(num_views);
    // Band of each row pixel i, and the pixels i whose band holds the label in work.
    std::vector<int> lo(width, 0), hi(width, labels.count - 1), sel(width);
    for (const int y : rows) {
      const uchar* mask_row = ref_mask.ptr<uchar>(y);
      const float* theta_row = ref_theta.ptr<float>(y);
      int count = 0;
      for (int x = 0; x < width; ++x) {
        if (mask_row[x]) columns[count++] = x;
      }
      if (count == 0) continue;
      int row_lo = 0, row_hi = labels.count - 1;
      if (!band_lo.empty()) {
        row_lo = labels.count;
        row_hi = -1;
        for (int i = 0; i < count; ++i) {
          lo[i] = std::max(0, band_lo.at<int>(y, columns[i]));
          hi[i] = std::min(labels.count - 1, band_hi.at<int>(y, columns[i]));
          row_lo = std::min(row_lo, lo[i]);
          row_hi = std::max(row_hi, hi[i]);
        }
      }
      for (int i = 0; i < count; ++i) {
        const int x = columns[i];
        for (int l = 0; l < num_levels; ++l) {
          ref_values[(2 * l) * width + i] = ref_re[l].at<float>(y, x);
          ref_values[(2 * l + 1) * width + i] = ref_im[l].at<float>(y, x);
        }
        const Eigen::Vector2d n = ref.Normalize(Eigen::Vector2d(x, y));
        const Eigen::Vector3d ray(n.x(), n.y(), 1.0);
        for (int v = 0; v < num_views; ++v) {
          const Eigen::Vector3d d = views[v].rotation * ray;
          const size_t at = static_cast<size_t>(v) * width + i;
          dir_x[at] = static_cast<float>(d.x());
          dir_y[at] = static_cast<float>(d.y());
          dir_z[at] = static_cast<float>(d.z());
          float transversal = 1.0f;
          if (options.epipolar_weighting) {
            const Eigen::Vector3d& e = epipole[v];
            const double ex = e.z() * x - e.x(), ey = e.z() * y - e.y();
            double sin2 = 1.0;
            if (std::hypot(ex, ey) > 1e-12) {
              const double s = std::sin(theta_row[x] - std::atan2(ey, ex));
              sin2 = s * s;
            }
            transversal = static_cast<float>(options.epipolar_eta + sin2);
          }
          pair_weight[at] = axis_weight[v] * transversal;
          if (options.plane_jacobian) {
            const double theta = theta_row[x];
            const Eigen::Vector3d tangent =
                views[v].rotation *
                Eigen::Vector3d(std::cos(theta) / ref.fx, std::sin(theta) / ref.fy, 0.0);
            tan_x[at] = static_cast<float>(tangent.x());
            tan_y[at] = static_cast<float>(tangent.y());
            tan_z[at] = static_cast<float>(tangent.z());
            ref_c2[i] = static_cast<float>(std::cos(2 * theta));
            ref_s2[i] = static_cast<float>(std::sin(2 * theta));
          }
        }
      }
      for (int k = row_lo; k <= row_hi; ++k) {
        int num_sel = 0;
        for (int i = 0; i < count; ++i) {
          if (band_lo.empty() || (k >= lo[i] && k <= hi[i])) sel[num_sel++] = i;
        }
        if (num_sel == 0) continue;
        const float u = inverse_depth[k];
        for (int v = 0; v < num_views; ++v) {
          const SweepView& view = views[v];
          const Camera& cam = *view.camera;
          const float ox = static_cast<float>(u * view.origin.x());
          const float oy = static_cast<float>(u * view.origin.y());
          const float oz = static_cast<float>(u * view.origin.z());
          const float* dx = &dir_x[static_cast<size_t>(v) * width];
          const float* dy = &dir_y[static_cast<size_t>(v) * width];
          const float* dz = &dir_z[static_cast<size_t>(v) * width];
          // Projection (vectorised): normalised coordinates, then pixels.
          for (int j = 0; j < num_sel; ++j) {
            const int i = sel[j];
            const float hz = oz + dz[i];
            if (options.plane_jacobian) {
              // Image direction in v of the tangent at (hx, hy, hz) / z, then
              // ρ = e^{2iθ_r} · conj(e^{2iθ'_v}).
              const size_t at = static_cast<size_t>(v) * width + i;
              const float hx = ox + dx[i], hy = oy + dy[i];
              const float jx = static_cast<float>(cam.fx) * (tan_x[at] * hz - hx * tan_z[at]);
              const float jy = static_cast<float>(cam.fy) * (tan_y[at] * hz - hy * tan_z[at]);
              const float n2 = jx * jx + jy * jy;
              if (n2 > 0.0f) {
                const float c2 = (jx * jx - jy * jy) / n2, s2 = 2.0f * jx * jy / n2;
                rot_re[i] = ref_c2[i] * c2 + ref_s2[i] * s2;
                rot_im[i] = ref_s2[i] * c2 - ref_c2[i] * s2;
              } else {
                rot_re[i] = rho_re[v];
                rot_im[i] = rho_im[v];
              }
            } else {
              rot_re[i] = rho_re[v];
              rot_im[i] = rho_im[v];
            }
            const float inv = hz > 1e-6f ? 1.0f / hz : 0.0f;
            inside[i] = hz > 1e-6f ? 1.0f : 0.0f;
            px[i] = (ox + dx[i]) * inv;
            py[i] = (oy + dy[i]) * inv;
          }
          if (view.has_distortion) {
            for (int j = 0; j < num_sel; ++j) {
              const int i = sel[j];
              double dpx, dpy;
              if (!view.Project(px[i], py[i], 1.0, &dpx, &dpy)) continue;
              px[i] = static_cast<float>((dpx - cam.cx) / cam.fx);
              py[i] = static_cast<float>((dpy - cam.cy) / cam.fy);
            }
          }
          const float fx = static_cast<float>(cam.fx), fy = static_cast<float>(cam.fy);
          const float cx = static_cast<float>(cam.cx), cy = static_cast<float>(cam.cy);
          const float x_max = cam.width - 0.5f, y_max = cam.height - 0.5f;
          for (int j = 0; j < num_sel; ++j) {
            const int i = sel[j];
            px[i] = fx * px[i] + cx;
            py[i] = fy * py[i] + cy;
            const bool in_image =
                px[i] >= -0.5f && py[i] >= -0.5f && px[i] < x_max && py[i] < y_max;
            inside[i] = in_image ? inside[i] : 0.0f;
            sum[i] = 0.0f;
          }
          const cv::Mat& view_mask = pyramids[adjacent[v]].levels[0].mask;
          for (int j = 0; j < num_sel; ++j) {
            const int i = sel[j];
            if (inside[i] == 0.0f) continue;
            if (!view_mask.at<uchar>(NearestPixel(py[i]), NearestPixel(px[i]))) inside[i] = 0.0f;
          }
          // Levels: bilinear (re, im), roll, distance to the reference, truncation.
          for (int l = 0; l < num_levels; ++l) {
            if (level_weight[l] == 0) continue;
            const cv::Mat& field = fields[v][l];
            const int lw = field.cols, lh = field.rows;
            const float scale = 1.0f / static_cast<float>(1 << l);
            const float max_x = static_cast<float>(lw - 1), max_y = static_cast<float>(lh - 1);
            const int last_x = std::max(lw - 2, 0), last_y = std::max(lh - 2, 0);
            const float* data = field.ptr<float>(0);
            const size_t stride = field.step1();  // floats per row
            const int step_x = lw > 1 ? 2 : 0;
            const size_t step_y = lh > 1 ? stride : 0;
            const float* rre = &ref_values[(2 * l) * width];
            const float* rim = &ref_values[(2 * l + 1) * width];
            const float lambda = level_weight[l];
            for (int j = 0; j < num_sel; ++j) {
              const int i = sel[j];
              if (inside[i] == 0.0f) continue;  // costs the truncation anyway
              const float sx = std::clamp(px[i] * scale, 0.0f, max_x);
              const float sy = std::clamp(py[i] * scale, 0.0f, max_y);
              const int x0 = std::min(static_cast<int>(sx), last_x);
              const int y0 = std::min(static_cast<int>(sy), last_y);
              const float ax = sx - x0, ay = sy - y0;
              const float* p00 = data + y0 * stride + 2 * x0;
              const float* p10 = p00 + step_y;
              const float top_re = p00[0] + ax * (p00[step_x] - p00[0]);
              const float top_im = p00[1] + ax * (p00[step_x + 1] - p00[1]);
              const float bottom_re = p10[0] + ax * (p10[step_x] - p10[0]);
              const float bottom_im = p10[1] + ax * (p10[step_x + 1] - p10[1]);
              const float re = top_re + ay * (bottom_re - top_re);
              const float im = top_im + ay * (bottom_im - top_im);
              const float dre = rre[i] - (rot_re[i] * re - rot_im[i] * im);
              const float dim = rim[i] - (rot_re[i] * im + rot_im[i] * re);
              sum[i] += lambda * std::min(std::sqrt(dre * dre + dim * dim), truncation);
            }
          }
          float* out = &view_cost[static_cast<size_t>(v) * width];
          for (int j = 0; j < num_sel; ++j) {
            const int i = sel[j];
            out[i] = inside[i] != 0.0f ? sum[i] : truncation;
          }
        }
        // Best views per pixel.
        float* cost_row = cost_data + k * slice + static_cast<size_t>(y) * width;
        for (int j = 0; j < num_sel; ++j) {
          const int i = sel[j];
          for (int v = 0; v < num_views; ++v) {
            costs[v] = view_cost[static_cast<size_t>(v) * width + i];
            weights[v] = pair_weight[static_cast<size_t>(v) * width + i];
          }
          cost_row[columns[i]] =
              internal::BestViewsMean(costs.data(), weights.data(), num_views, views_kept);
        }
      }
    }
  };
  ParallelFor(0, height, options.num_threads, Split::kInterleaved, worker);
  return result;
}

}  // namespace hair4d
