#include "core/stereo/line_cost.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "core/stereo/internal/sweep_geometry.h"
#include "core/util/error.h"

namespace hair4d {
namespace {

constexpr int kMaxSamples = 3 * (2 * 32 + 1);

// Bilinear value of a CV_32F map at (x, y); false outside [0, w−1] × [0, h−1].
bool SampleBilinear(const cv::Mat& map, double x, double y, float* value) {
  if (!(x >= 0 && y >= 0 && x <= map.cols - 1 && y <= map.rows - 1)) return false;
  const int x0 = std::min(static_cast<int>(x), map.cols - 2 < 0 ? 0 : map.cols - 2);
  const int y0 = std::min(static_cast<int>(y), map.rows - 2 < 0 ? 0 : map.rows - 2);
  const int x1 = std::min(x0 + 1, map.cols - 1), y1 = std::min(y0 + 1, map.rows - 1);
  const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
  const float* r0 = map.ptr<float>(y0);
  const float* r1 = map.ptr<float>(y1);
  const float top = r0[x0] + fx * (r0[x1] - r0[x0]);
  const float bottom = r1[x0] + fx * (r1[x1] - r1[x0]);
  *value = top + fy * (bottom - top);
  return true;
}

bool InMask(const cv::Mat& mask, double x, double y) {
  const int xi = static_cast<int>(std::lround(x)), yi = static_cast<int>(std::lround(y));
  if (xi < 0 || yi < 0 || xi >= mask.cols || yi >= mask.rows) return false;
  return mask.at<uchar>(yi, xi) != 0;
}

// (1 − ZNCC) / 2 of two sample sets, or 1 when either is flat.
float NccCost(const float* a, const float* b, int n, double min_variance) {
  double sa = 0, sb = 0;
  for (int i = 0; i < n; ++i) {
    sa += a[i];
    sb += b[i];
  }
  const double ma = sa / n, mb = sb / n;
  double vaa = 0, vbb = 0, vab = 0;
  for (int i = 0; i < n; ++i) {
    const double da = a[i] - ma, db = b[i] - mb;
    vaa += da * da;
    vbb += db * db;
    vab += da * db;
  }
  if (vaa / n < min_variance || vbb / n < min_variance) return 1.0f;
  const double ncc = vab / std::sqrt(vaa * vbb);
  return static_cast<float>(std::clamp((1.0 - ncc) / 2.0, 0.0, 1.0));
}

void Require(bool ok, const std::string& field, double value, const std::string& rule) {
  if (!ok) {
    throw OptionsError("LineCostOptions." + field,
                       "value " + std::to_string(value) + " is invalid: " + rule);
  }
}

}  // namespace

void LineCostOptions::Validate() const {
  Require(half_samples >= 1 && half_samples <= 32, "half_samples", half_samples,
          "must be in [1, 32]");
  Require(sample_spacing_px > 0 && sample_spacing_px <= 4, "sample_spacing_px", sample_spacing_px,
          "must be in (0, 4]");
  Require(width_samples == 1 || width_samples == 3, "width_samples", width_samples,
          "must be 1 or 3");
  Require(photometric_weight >= 0 && photometric_weight <= 1, "photometric_weight",
          photometric_weight, "must be in [0, 1]");
  Require(views_kept >= 1 && views_kept <= 16, "views_kept", views_kept, "must be in [1, 16]");
  Require(min_variance >= 0 && min_variance <= 1, "min_variance", min_variance,
          "must be in [0, 1]");
}

LineCost::LineCost(const std::vector<Camera>& cameras, const std::vector<cv::Mat>& greys,
                   const std::vector<OrientationField>& fields, int reference,
                   const LineCostOptions& options)
    : cameras_(cameras), greys_(greys), fields_(fields), reference_(reference), options_(options) {
  options_.Validate();
  const int n = static_cast<int>(cameras.size());
  if (static_cast<int>(greys.size()) != n || static_cast<int>(fields.size()) != n) {
    throw MismatchError("line cost", std::to_string(n) + " cameras but " +
                                         std::to_string(greys.size()) + " images and " +
                                         std::to_string(fields.size()) + " orientation fields");
  }
  if (reference < 0 || reference >= n) {
    throw MismatchError("line cost", "reference view " + std::to_string(reference) +
                                         " is not one of the " + std::to_string(n) + " cameras");
  }
  for (int i = 0; i < n; ++i) {
    const Camera& c = cameras[i];
    if (greys[i].type() != CV_32F || greys[i].cols != c.width || greys[i].rows != c.height ||
        fields[i].re.cols != c.width || fields[i].re.rows != c.height) {
      throw MismatchError("line cost", "camera " + c.name +
                                           ": the grey image (CV_32F) and orientation field "
                                           "must have the camera's size");
    }
  }
  if (options_.source_views.empty()) {
    for (int i = 0; i < n; ++i) {
      if (i != reference) sources_.push_back(i);
    }
  } else {
    for (int j : options_.source_views) {
      if (j < 0 || j >= n || j == reference) {
        throw MismatchError(
            "line cost", "source view " + std::to_string(j) + " is not another camera of the rig");
      }
      sources_.push_back(j);
    }
  }
  for (int j : sources_) {
    const Camera& r = cameras[reference];
    const Camera& v = cameras[j];
    transforms_.push_back({v.R * r.R.transpose(), v.R * r.Center() + v.t});
  }
  const Camera& r = cameras[reference];
  rays_.create(r.height, r.width, CV_32FC2);
  for (int y = 0; y < r.height; ++y) {
    auto* row = rays_.ptr<cv::Vec2f>(y);
    for (int x = 0; x < r.width; ++x) {
      const Eigen::Vector2d n = r.Normalize(Eigen::Vector2d(x, y));
      row[x] = cv::Vec2f(static_cast<float>(n.x()), static_cast<float>(n.y()));
    }
  }
}

Eigen::Vector2d LineCost::Ray(const Eigen::Vector2d& pixel) const {
  const Camera& r = cameras_[reference_];
  if (!r.HasDistortion()) {
    return {(pixel.x() - r.cx) / r.fx, (pixel.y() - r.cy) / r.fy};
  }
  const double x = std::clamp(pixel.x(), 0.0, r.width - 1.0);
  const double y = std::clamp(pixel.y(), 0.0, r.height - 1.0);
  const int x0 = std::min(static_cast<int>(x), std::max(r.width - 2, 0));
  const int y0 = std::min(static_cast<int>(y), std::max(r.height - 2, 0));
  const int x1 = std::min(x0 + 1, r.width - 1), y1 = std::min(y0 + 1, r.height - 1);
  const double fx = x - x0, fy = y - y0;
  const cv::Vec2f a = rays_.at<cv::Vec2f>(y0, x0), b = rays_.at<cv::Vec2f>(y0, x1);
  const cv::Vec2f c = rays_.at<cv::Vec2f>(y1, x0), d = rays_.at<cv::Vec2f>(y1, x1);
  Eigen::Vector2d out;
  for (int i = 0; i < 2; ++i) {
    const double top = a[i] + fx * (b[i] - a[i]);
    const double bottom = c[i] + fx * (d[i] - c[i]);
    out[i] = top + fy * (bottom - top);
  }
  // Extrapolate linearly beyond the border (pixels within half a pixel of it).
  const double ex = pixel.x() - x, ey = pixel.y() - y;
  if (ex != 0 || ey != 0) out += Eigen::Vector2d(ex / r.fx, ey / r.fy);
  return out;
}

LineCostValue LineCost::Cost(const Eigen::Vector2d& pixel, double depth_m,
                             const Eigen::Vector3d& tangent_in_cam) const {
  LineCostValue value;
  const Camera& ref = cameras_[reference_];
  if (!(depth_m > 0)) return value;
  const Eigen::Vector2d n0 = Ray(pixel);
  const Eigen::Vector3d x0(n0.x() * depth_m, n0.y() * depth_m, depth_m);
  const Eigen::Vector3d& t = tangent_in_cam;

  // The line's image direction at the pixel: the projection of x0 + ε t.
  const double eps = depth_m / ref.fx;
  const Eigen::Vector3d x1 = x0 + eps * t;
  if (x1.z() <= 1e-9) return value;
  Eigen::Vector2d u(ref.fx * (x1.x() / x1.z() - n0.x()), ref.fy * (x1.y() / x1.z() - n0.y()));
  const double u_norm = u.norm();
  if (u_norm < 1e-3) return value;  // the line runs along the ray
  u /= u_norm;
  const Eigen::Vector2d across(-u.y(), u.x());
  const Eigen::Vector3d x0_cross_t = x0.cross(t);

  const int half = options_.half_samples;
  const int along = 2 * half + 1;
  const int width = options_.width_samples;
  const int count = along * width;
  const double s = options_.sample_spacing_px;
  std::array<Eigen::Vector3d, kMaxSamples> points;  // reference camera frame
  std::array<float, kMaxSamples> ref_values;
  for (int k = -half; k <= half; ++k) {
    const Eigen::Vector2d xk = pixel + (k * s) * u;
    const Eigen::Vector2d nk = Ray(xk);
    const Eigen::Vector3d rk(nk.x(), nk.y(), 1.0);
    const Eigen::Vector3d rk_cross_t = rk.cross(t);
    const double denom = rk_cross_t.squaredNorm();
    if (denom < 1e-12) return value;
    const double z = x0_cross_t.dot(rk_cross_t) / denom;
    if (!(z > 1e-6)) return value;
    for (int w = 0; w < width; ++w) {
      const int offset = width == 1 ? 0 : w - 1;
      const int index = (k + half) * width + w;
      const Eigen::Vector2d xs = xk + (offset * s) * across;
      const Eigen::Vector2d ns = offset == 0 ? nk : Ray(xs);
      points[index] = Eigen::Vector3d(ns.x() * z, ns.y() * z, z);
      if (!SampleBilinear(greys_[reference_], xs.x(), xs.y(), &ref_values[index])) return value;
    }
  }

  std::array<float, 16> view_costs;
  int seen = 0;
  std::array<float, kMaxSamples> values;
  std::array<Eigen::Vector2d, kMaxSamples> pixels;
  const double w_photo = options_.photometric_weight;
  for (size_t v = 0; v < sources_.size(); ++v) {
    const int j = sources_[v];
    const internal::SweepView view(ref, cameras_[j]);
    const Source& tr = transforms_[v];
    bool sees = true;
    for (int i = 0; i < count && sees; ++i) {
      const Eigen::Vector3d pj = tr.R * points[i] + tr.t;
      double px, py;
      if (!view.Project(pj.x(), pj.y(), pj.z(), &px, &py) ||
          !SampleBilinear(greys_[j], px, py, &values[i])) {
        sees = false;
        break;
      }
      pixels[i] = {px, py};
    }
    if (!sees) continue;
    const float photometric =
        NccCost(ref_values.data(), values.data(), count, options_.min_variance);
    const OrientationField& field = fields_[j];
    double geometric = 0;
    const int centre = width == 1 ? 0 : 1;
    for (int k = 0; k < along; ++k) {
      const Eigen::Vector2d& q = pixels[k * width + centre];
      if (!InMask(field.mask, q.x(), q.y())) {
        geometric += 1.0;
        continue;
      }
      const Eigen::Vector2d d = pixels[std::min(k + 1, along - 1) * width + centre] -
                                pixels[std::max(k - 1, 0) * width + centre];
      const double len2 = d.squaredNorm();
      float re = 0, im = 0;
      SampleBilinear(field.re, q.x(), q.y(), &re);
      SampleBilinear(field.im, q.x(), q.y(), &im);
      if (len2 < 1e-12) {
        geometric += 0.5;
        continue;
      }
      const double c2 = (d.x() * d.x() - d.y() * d.y()) / len2;
      const double s2 = 2 * d.x() * d.y() / len2;
      geometric += (1.0 - (re * c2 + im * s2)) / 2.0;
    }
    geometric /= along;
    view_costs[seen++] = static_cast<float>((1.0 - w_photo) * std::clamp(geometric, 0.0, 1.0) +
                                            w_photo * photometric);
  }
  value.views_seen = seen;
  if (seen == 0) return value;
  const int kept = std::min<int>(options_.views_kept, static_cast<int>(sources_.size()));
  std::sort(view_costs.begin(), view_costs.begin() + seen);
  double sum = 0;
  for (int i = 0; i < kept; ++i) sum += i < seen ? view_costs[i] : 1.0f;
  value.cost = static_cast<float>(sum / kept);
  return value;
}

Eigen::Vector3d LineTangentInCam(const Camera& camera, const Eigen::Vector2d& pixel,
                                 double theta_rad, double depth_m, double phi_rad) {
  const Eigen::Vector3d x0 = camera.BackProjectCam(pixel, depth_m);
  const Eigen::Vector2d step(std::cos(theta_rad), std::sin(theta_rad));
  const Eigen::Vector3d x1 = camera.BackProjectCam(pixel + step, depth_m);
  const Eigen::Vector3d b = x0.normalized();
  Eigen::Vector3d a = x1 - x0;
  a -= a.dot(b) * b;
  a.normalize();
  return std::cos(phi_rad) * a + std::sin(phi_rad) * b;
}

}  // namespace hair4d
