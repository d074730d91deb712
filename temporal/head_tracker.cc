#include "temporal/head_tracker.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "core/util/error.h"
#include "core/util/parallel_for.h"
#include "temporal/state_codec.h"

namespace hair4d {
namespace {

constexpr uint32_t kStateMagic = 0x48454144;  // "HEAD"
constexpr uint32_t kStateVersion = 2;
// Band-pass of the grey images: difference of Gaussians, pixels. The fine one keeps the
// strands' clumps, the coarse one removes the shading.
constexpr double kFineSigma_px = 1.0;
constexpr double kCoarseSigma_px = 4.0;
// Anchor: a surface point is seen by a camera with a depth map when its depth there
// agrees this well, metres.
constexpr double kSeenDepthTolerance_m = 0.004;
// A sample faces a camera when the proxy's outward direction at it makes less than about
// 78° with the direction toward the camera.
constexpr double kFacingCos = 0.2;
// A view weighs the particles only with this many samples facing it.
constexpr int kMinViewSamples = 30;
constexpr int kImageMargin_px = 2;
// Spread of the particles' velocities at the first frame, in per-frame sigmas.
constexpr double kStartVelocitySpread = 10.0;

void Check(bool ok, const std::string& field, double value, const std::string& rule) {
  if (ok) return;
  std::ostringstream s;
  s << value << " " << rule;
  throw OptionsError(field, s.str());
}

cv::Mat BandPass(const cv::Mat& grey) {
  cv::Mat f, fine, coarse;
  grey.convertTo(f, CV_32F);
  cv::GaussianBlur(f, fine, cv::Size(0, 0), kFineSigma_px);
  cv::GaussianBlur(f, coarse, cv::Size(0, 0), kCoarseSigma_px);
  return fine - coarse;
}

// Bilinear sample of a CV_32F image at pixel centre coordinates; the caller keeps p
// at least one pixel inside.
float Bilinear(const cv::Mat& image, const Eigen::Vector2d& p) {
  const int x0 = static_cast<int>(std::floor(p.x())), y0 = static_cast<int>(std::floor(p.y()));
  const float ax = static_cast<float>(p.x() - x0), ay = static_cast<float>(p.y() - y0);
  const float* r0 = image.ptr<float>(y0);
  const float* r1 = image.ptr<float>(y0 + 1);
  return (1 - ay) * ((1 - ax) * r0[x0] + ax * r0[x0 + 1]) +
         ay * ((1 - ax) * r1[x0] + ax * r1[x0 + 1]);
}

bool InsideForSampling(const Camera& camera, const Eigen::Vector2d& p) {
  return p.x() >= kImageMargin_px && p.y() >= kImageMargin_px &&
         p.x() < camera.width - 1 - kImageMargin_px && p.y() < camera.height - 1 - kImageMargin_px;
}

struct NccSums {
  double a = 0, b = 0, aa = 0, bb = 0, ab = 0;
  int n = 0;
  void Add(double x, double y) {
    a += x, b += y, aa += x * x, bb += y * y, ab += x * y;
    ++n;
  }
  double Ncc() const {
    if (n < 2) return 0.0;
    const double va = aa - a * a / n, vb = bb - b * b / n, cov = ab - a * b / n;
    if (va <= 1e-12 || vb <= 1e-12) return 0.0;
    return cov / std::sqrt(va * vb);
  }
};

}  // namespace

void HeadTrackerOptions::Validate() const {
  Check(particles >= 16 && particles <= 20000, "HeadTrackerOptions.particles", particles,
        "is outside [16, 20000]");
  Check(position_sigma_m > 0 && std::isfinite(position_sigma_m),
        "HeadTrackerOptions.position_sigma_m", position_sigma_m, "is not above 0 m");
  Check(rotation_sigma_rad > 0 && std::isfinite(rotation_sigma_rad),
        "HeadTrackerOptions.rotation_sigma_rad", rotation_sigma_rad, "is not above 0 rad");
  Check(resample_ess_share > 0 && resample_ess_share <= 1, "HeadTrackerOptions.resample_ess_share",
        resample_ess_share, "is outside (0, 1]");
  Check(appearance_points >= 50 && appearance_points <= 20000,
        "HeadTrackerOptions.appearance_points", appearance_points, "is outside [50, 20000]");
  Check(survival_share > 0 && survival_share < 1, "HeadTrackerOptions.survival_share",
        survival_share, "is outside (0, 1)");
  Check(silhouette_weight >= 0 && silhouette_weight <= 10, "HeadTrackerOptions.silhouette_weight",
        silhouette_weight, "is outside [0, 10]");
  Check(upper_share > 0 && upper_share <= 1, "HeadTrackerOptions.upper_share", upper_share,
        "is outside (0, 1]");
  Check(reanchor_share >= 0 && reanchor_share <= 1, "HeadTrackerOptions.reanchor_share",
        reanchor_share, "is outside [0, 1]");
  Check(seed >= 0, "HeadTrackerOptions.seed", seed, "is negative");
  Check(layers >= 1 && layers <= 10, "HeadTrackerOptions.layers", layers, "is outside [1, 10]");
  Check(num_threads >= 1 && num_threads <= 64, "HeadTrackerOptions.num_threads", num_threads,
        "is outside [1, 64]");
}

namespace {

Eigen::Quaterniond RotationOf(const Eigen::Vector3d& rotation_vector) {
  const double angle = rotation_vector.norm();
  return angle > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(angle, rotation_vector / angle))
                   : Eigen::Quaterniond::Identity();
}

}  // namespace

double HairFillShare(const cv::Mat& hair) {
  if (hair.empty()) return 0.0;
  std::vector<cv::Point> pixels, hull;
  cv::findNonZero(hair, pixels);
  if (pixels.size() < 3) return 0.0;
  cv::convexHull(pixels, hull);
  // Pixel centres span one pixel less than the pixels: the hull is grown by half a pixel's
  // perimeter (area + perimeter / 2 + 1 is the pixel count of a filled convex region).
  const double area = cv::contourArea(hull) + cv::arcLength(hull, true) / 2.0 + 1.0;
  return std::min(1.0, static_cast<double>(pixels.size()) / area);
}

namespace {

// The views' mean HairFillShare: of their hair masks, or without masks of the depth maps'
// valid pixels, closed over gaps of a few pixels; NaN where no view has any.
double MeanFillShare(const HeadFrame& frame) {
  double sum = 0.0;
  int views = 0;
  auto add = [&](const cv::Mat& hair) {
    if (cv::countNonZero(hair) == 0) return;
    sum += HairFillShare(hair);
    ++views;
  };
  for (const cv::Mat& mask : frame.masks) add(mask);
  if (frame.masks.empty() && frame.depths != nullptr) {
    const cv::Mat close = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(7, 7));
    for (const DepthMap& depth : *frame.depths) {
      cv::Mat valid = depth.depth_m == depth.depth_m;  // false on NaN
      cv::morphologyEx(valid, valid, cv::MORPH_CLOSE, close);
      add(valid);
    }
  }
  return views > 0 ? sum / views : std::nan("");
}

}  // namespace

Eigen::Isometry3d HeadPose(const Eigen::Quaterniond& rotation, const Eigen::Vector3d& centre) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = rotation.normalized().toRotationMatrix();
  pose.translation() = centre;
  return pose;
}

HeadTracker::HeadTracker(const HeadTrackerOptions& options, std::vector<Camera> cameras)
    : options_(options), cameras_(std::move(cameras)), random_(options.seed) {
  options_.Validate();
  // Image y points down in an upright camera: up is minus the mean of the cameras' y axes.
  up_ = Eigen::Vector3d::Zero();
  for (const Camera& camera : cameras_) up_ -= camera.R.row(1).transpose();
  up_ = up_.norm() > 0 ? up_.normalized() : Eigen::Vector3d::UnitY();
}

std::vector<Eigen::Vector3d> HeadTracker::SurfacePoints(const HeadFrame& frame, int stride) {
  std::vector<Eigen::Vector3d> points;
  if (frame.depths != nullptr) {
    for (const DepthMap& depth : *frame.depths) {
      for (int y = 0; y < depth.height(); y += stride) {
        const float* row = depth.depth_m.ptr<float>(y);
        for (int x = 0; x < depth.width(); x += stride) {
          if (!std::isnan(row[x])) points.push_back(depth.camera.BackProject({x, y}, row[x]));
        }
      }
    }
  } else if (frame.points != nullptr) {
    points = *frame.points;
  }
  return points;
}

bool HeadTracker::Anchor(const HeadFrame& frame, const std::vector<cv::Mat>& band,
                         const Eigen::Isometry3d& world_from_head) {
  // Every valid depth pixel of every reference view (or the given points), then a fixed
  // stride down to the sample count (the order is the views', rows', columns').
  std::vector<Eigen::Vector3d> points = SurfacePoints(frame, 1);
  if (points.empty()) return false;
  if (points.size() < static_cast<size_t>(kMinViewSamples)) return false;
  // The upper share of the points (along the cameras' mean up direction): hair near the
  // roots, which moves with the head; lower hair lags and sways.
  if (options_.upper_share < 1.0) {
    std::vector<double> heights;
    for (const auto& p : points) heights.push_back(up_.dot(p));
    std::vector<double> sorted = heights;
    const size_t k = static_cast<size_t>((1.0 - options_.upper_share) * (sorted.size() - 1));
    std::nth_element(sorted.begin(), sorted.begin() + k, sorted.end());
    const double cut = sorted[k];
    std::vector<Eigen::Vector3d> upper;
    for (size_t i = 0; i < points.size(); ++i) {
      if (heights[i] >= cut) upper.push_back(points[i]);
    }
    points = std::move(upper);
  }
  const size_t stride = std::max<size_t>(1, points.size() / options_.appearance_points);
  // Camera index of each depth map (by name), for the depth agreement test.
  std::vector<const DepthMap*> depth_of_camera(cameras_.size(), nullptr);
  if (frame.depths != nullptr) {
    for (const DepthMap& depth : *frame.depths) {
      for (size_t c = 0; c < cameras_.size(); ++c) {
        if (cameras_[c].name == depth.camera.name) depth_of_camera[c] = &depth;
      }
    }
  }
  const Eigen::Isometry3d head_from_world = world_from_head.inverse();
  const Eigen::Vector3d centre_w = world_from_head * proxy_.centre_m;
  std::vector<Sample> samples;
  for (size_t i = 0; i < points.size(); i += stride) {
    const Eigen::Vector3d& x = points[i];
    Sample s;
    s.in_head = head_from_world * x;
    s.reference.assign(cameras_.size(), std::numeric_limits<float>::quiet_NaN());
    int seen = 0;
    for (size_t c = 0; c < cameras_.size(); ++c) {
      const Camera& camera = cameras_[c];
      const Eigen::Vector3d in_cam = camera.R * x + camera.t;
      if (in_cam.z() <= 0) continue;
      const Eigen::Vector2d p = camera.ProjectCam(in_cam);
      if (!InsideForSampling(camera, p)) continue;
      if (depth_of_camera[c] != nullptr) {
        const float d = depth_of_camera[c]->depth_m.at<float>(static_cast<int>(std::lround(p.y())),
                                                              static_cast<int>(std::lround(p.x())));
        if (std::isnan(d) || std::abs(d - in_cam.z()) > kSeenDepthTolerance_m) continue;
      } else {
        const Eigen::Vector3d out = (x - centre_w).normalized();
        if (out.dot((camera.Center() - x).normalized()) < kFacingCos) continue;
      }
      s.reference[c] = Bilinear(band[c], p);
      ++seen;
    }
    if (seen > 0) samples.push_back(std::move(s));
  }
  if (samples.size() < static_cast<size_t>(kMinViewSamples)) return false;
  samples_ = std::move(samples);
  return true;
}

std::vector<HeadTracker::ViewSet> HeadTracker::FacingViews(const Particle& at,
                                                           const std::vector<cv::Mat>& masks,
                                                           int* views_empty) const {
  std::vector<ViewSet> views(cameras_.size());
  const Eigen::Matrix3d r = at.rotation.toRotationMatrix();
  for (size_t c = 0; c < cameras_.size(); ++c) {
    if (!masks.empty() && cv::countNonZero(masks[c]) == 0) {
      ++*views_empty;
      continue;
    }
    const Eigen::Vector3d eye = cameras_[c].Center();
    ViewSet& view = views[c];
    for (size_t i = 0; i < samples_.size(); ++i) {
      const float ref = samples_[i].reference[c];
      if (std::isnan(ref)) continue;
      const Eigen::Vector3d out = r * (samples_[i].in_head - proxy_.centre_m).normalized();
      const Eigen::Vector3d x = r * samples_[i].in_head + at.centre;
      if (out.dot((eye - x).normalized()) < kFacingCos) continue;
      view.samples.push_back(static_cast<int>(i));
      view.reference.push_back(ref);
    }
    if (view.samples.size() < static_cast<size_t>(kMinViewSamples)) view = ViewSet{};
  }
  return views;
}

double HeadTracker::LogLikelihood(const Particle& particle, const std::vector<ViewSet>& views,
                                  const std::vector<cv::Mat>& band,
                                  const std::vector<cv::Mat>& masks,
                                  std::vector<double>* ncc) const {
  const Eigen::Matrix3d r = particle.rotation.toRotationMatrix();
  double log_l = 0.0;
  if (ncc != nullptr) ncc->assign(cameras_.size(), std::numeric_limits<double>::quiet_NaN());
  for (size_t c = 0; c < cameras_.size(); ++c) {
    const ViewSet& view = views[c];
    if (view.samples.empty()) continue;
    const Camera& camera = cameras_[c];
    const Eigen::Matrix3d kr = camera.R * r;
    const Eigen::Vector3d kt = camera.R * particle.centre + camera.t;
    NccSums sums;
    int inside = 0;
    for (size_t k = 0; k < view.samples.size(); ++k) {
      const Eigen::Vector3d in_cam = kr * samples_[view.samples[k]].in_head + kt;
      if (in_cam.z() <= 0) continue;
      const Eigen::Vector2d p = camera.ProjectCam(in_cam);
      if (!InsideForSampling(camera, p)) continue;
      sums.Add(view.reference[k], Bilinear(band[c], p));
      if (masks.empty() || masks[c].at<uint8_t>(static_cast<int>(std::lround(p.y())),
                                                static_cast<int>(std::lround(p.x()))) != 0) {
        ++inside;
      }
    }
    const double n = static_cast<double>(view.samples.size());
    const double corr = sums.Ncc() * sums.n / n;  // samples off the image count as 0
    const double inside_share = masks.empty() ? 1.0 : inside / n;
    log_l -= (1.0 - corr) + options_.silhouette_weight * (1.0 - inside_share);
    if (ncc != nullptr) (*ncc)[c] = corr;
  }
  return log_l;
}

HeadTracker::Particle HeadTracker::Estimate() const {
  const size_t best = std::max_element(weights_.begin(), weights_.end()) - weights_.begin();
  if (options_.mode_estimate) return particles_[best];
  Eigen::Vector4d q_sum = Eigen::Vector4d::Zero();
  Eigen::Vector3d c_sum = Eigen::Vector3d::Zero();
  const Eigen::Quaterniond& ref = particles_[best].rotation;
  for (size_t i = 0; i < particles_.size(); ++i) {
    Eigen::Vector4d q = particles_[i].rotation.coeffs();
    if (q.dot(ref.coeffs()) < 0) q = -q;
    q_sum += weights_[i] * q;
    c_sum += weights_[i] * particles_[i].centre;
  }
  Particle out;
  out.rotation = Eigen::Quaterniond(q_sum).normalized();
  out.centre = c_sum;
  for (size_t i = 0; i < particles_.size(); ++i) {
    out.angular_velocity += weights_[i] * particles_[i].angular_velocity;
    out.velocity += weights_[i] * particles_[i].velocity;
  }
  return out;
}

std::vector<int> HeadTracker::ResampleIndices() {
  // Systematic resampling: one uniform draw, N evenly spaced pointers.
  const size_t n = particles_.size();
  std::uniform_real_distribution<double> uniform(0.0, 1.0 / n);
  double u = uniform(random_), cumulative = weights_[0];
  std::vector<int> out;
  out.reserve(n);
  size_t i = 0;
  for (size_t k = 0; k < n; ++k) {
    const double target = u + static_cast<double>(k) / n;
    while (cumulative < target && i + 1 < n) cumulative += weights_[++i];
    out.push_back(static_cast<int>(i));
  }
  return out;
}

void HeadTracker::Resample() {
  const std::vector<int> pick = ResampleIndices();
  std::vector<Particle> out;
  out.reserve(pick.size());
  for (int i : pick) out.push_back(particles_[i]);
  particles_ = std::move(out);
  weights_.assign(particles_.size(), 1.0 / particles_.size());
}

HeadStep HeadTracker::Track(const HeadFrame& frame) {
  if (frame.grey.size() != cameras_.size() ||
      (!frame.masks.empty() && frame.masks.size() != cameras_.size())) {
    throw Error("head tracker", "frame " + std::to_string(frame.frame) + " has " +
                                    std::to_string(frame.grey.size()) + " images for " +
                                    std::to_string(cameras_.size()) + " cameras");
  }
  HeadStep step;
  step.frame = frame.frame;
  std::vector<cv::Mat> band(frame.grey.size());
  for (size_t c = 0; c < band.size(); ++c) band[c] = BandPass(frame.grey[c]);

  if (!started()) {
    // The first frame with depth: the proxy, the head frame and the first anchor.
    const std::vector<Eigen::Vector3d> points = SurfacePoints(frame, 2);
    if (points.size() < static_cast<size_t>(kMinViewSamples)) return step;
    // The head frame's origin (HeadCentre): the centroid of the surface points, or the
    // least-squares sphere through them (|p − c|² = r² is linear in c and r² − |c|²).
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& p : points) mean += p;
    mean /= static_cast<double>(points.size());
    step.fill_share = MeanFillShare(frame);
    step.sphere_centre = options_.centre == HeadCentre::kSphere ||
                         (options_.centre == HeadCentre::kAuto &&
                          step.fill_share >= kSphereFillShare);  // false on NaN
    if (step.sphere_centre) {
      Eigen::Matrix4d normal = Eigen::Matrix4d::Zero();
      Eigen::Vector4d rhs = Eigen::Vector4d::Zero();
      for (const auto& p : points) {
        const Eigen::Vector4d row(2 * p.x(), 2 * p.y(), 2 * p.z(), 1.0);
        normal += row * row.transpose();
        rhs += row * p.squaredNorm();
      }
      mean = normal.ldlt().solve(rhs).head<3>();
    }
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const auto& p : points) cov += (p - mean) * (p - mean).transpose();
    cov /= static_cast<double>(points.size());
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(cov);
    proxy_.centre_m = Eigen::Vector3d::Zero();
    proxy_.axes = eigen.eigenvectors();
    // Semi-axes: the largest extent of the points along each axis from the centre.
    proxy_.semi_axes_m = Eigen::Vector3d::Zero();
    for (const auto& p : points) {
      proxy_.semi_axes_m =
          proxy_.semi_axes_m.cwiseMax((proxy_.axes.transpose() * (p - mean)).cwiseAbs());
    }
    const Eigen::Isometry3d pose = HeadPose(Eigen::Quaterniond::Identity(), mean);
    if (!Anchor(frame, band, pose)) return step;
    Particle start;
    start.centre = mean;
    // The velocity is not known yet: the particles start with a spread of velocities,
    // kStartVelocitySpread times the per-frame change.
    particles_.assign(options_.particles, start);
    std::normal_distribution<double> spread(0.0, kStartVelocitySpread);
    for (Particle& p : particles_) {
      for (int k = 0; k < 3; ++k)
        p.angular_velocity[k] = options_.rotation_sigma_rad * spread(random_);
      for (int k = 0; k < 3; ++k) p.velocity[k] = options_.position_sigma_m * spread(random_);
    }
    weights_.assign(options_.particles, 1.0 / options_.particles);
    estimates_ = {start, start};
    step.pose = pose;
    step.ess_share = 1.0;
    step.confidence = 1.0;
    step.anchored = true;
    step.samples = static_cast<int>(samples_.size());
    for (size_t c = 0; c < cameras_.size(); ++c) {
      if (!frame.masks.empty() && cv::countNonZero(frame.masks[c]) == 0) ++step.views_empty;
    }
    step.views_used = static_cast<int>(cameras_.size()) - step.views_empty;
    return step;
  }

  // Predict: each particle moves by its own velocity, which the noise changes (constant
  // velocity with Gaussian noise on the change per frame).
  const Particle last = estimates_[1];
  std::normal_distribution<double> normal(0.0, 1.0);
  const std::vector<Particle> prior = particles_;  // the poses at the last frame
  std::vector<int> prior_of(particles_.size());
  for (size_t i = 0; i < prior_of.size(); ++i) prior_of[i] = static_cast<int>(i);
  const auto move = [&](double scale) {
    for (size_t i = 0; i < particles_.size(); ++i) {
      Particle& p = particles_[i];
      for (int k = 0; k < 3; ++k)
        p.angular_velocity[k] += scale * options_.rotation_sigma_rad * normal(random_);
      for (int k = 0; k < 3; ++k)
        p.velocity[k] += scale * options_.position_sigma_m * normal(random_);
      const Particle& from = prior[prior_of[i]];
      p.rotation = (RotationOf(p.angular_velocity) * from.rotation).normalized();
      p.centre = from.centre + p.velocity;
    }
  };
  move(1.0);
  Particle predicted = last;
  predicted.rotation = (RotationOf(last.angular_velocity) * last.rotation).normalized();
  predicted.centre = last.centre + last.velocity;

  const std::vector<ViewSet> views = FacingViews(predicted, frame.masks, &step.views_empty);
  for (const ViewSet& v : views) step.views_used += v.samples.empty() ? 0 : 1;
  step.samples = static_cast<int>(samples_.size());
  if (step.views_used == 0) {
    // No view sees the head: no pose; the motion carries on from the prediction.
    estimates_ = {last, predicted};
    return step;
  }

  // Annealed layers (Deutscher et al. 2000): weigh, then, but for the last layer, resample
  // and move the survivors' velocities by noise that halves from layer to layer, so the
  // particles close in on the peak that six dimensions leave too few of them near.
  for (int layer = 0; layer < options_.layers; ++layer) {
    if (layer > 0) {
      std::vector<int> pick = ResampleIndices();
      std::vector<Particle> chosen(particles_.size());
      std::vector<int> chosen_prior(particles_.size());
      for (size_t i = 0; i < pick.size(); ++i) {
        chosen[i] = particles_[pick[i]];
        chosen_prior[i] = prior_of[pick[i]];
      }
      particles_ = std::move(chosen);
      prior_of = std::move(chosen_prior);
      weights_.assign(particles_.size(), 1.0 / particles_.size());
      move(std::pow(0.5, layer));
    }
    std::vector<double> log_l(particles_.size());
    ParallelFor(0, static_cast<int>(particles_.size()), options_.num_threads, Split::kBlocks,
                [&](const WorkerShare& share) {
                  for (int i : share)
                    log_l[i] = LogLikelihood(particles_[i], views, band, frame.masks, nullptr);
                });
    // The likelihood's sharpness: the exponent beta of L = exp(beta · log_l) for which the
    // effective sample size is survival_share of the particles (annealed particle filters,
    // Deutscher et al. 2000), so that the selection follows what the views can tell apart
    // whatever the texture and the noise (bisection in log beta).
    const double top = *std::max_element(log_l.begin(), log_l.end());
    const std::vector<double> carried = weights_;
    const auto weigh = [&](double beta, std::vector<double>* out) {
      double total = 0.0, sum_sq = 0.0;
      for (size_t i = 0; i < particles_.size(); ++i) {
        (*out)[i] = carried[i] * std::exp(beta * (log_l[i] - top));
        total += (*out)[i];
      }
      for (double& w : *out) {
        w = total > 0 ? w / total : 1.0 / out->size();
        sum_sq += w * w;
      }
      return 1.0 / sum_sq / static_cast<double>(out->size());
    };
    std::vector<double> weighed(particles_.size());
    double lo = std::log(1e-3), hi = std::log(1e7);
    for (int iter = 0; iter < 40; ++iter) {
      const double mid = 0.5 * (lo + hi);
      (weigh(std::exp(mid), &weighed) > options_.survival_share ? lo : hi) = mid;
    }
    step.ess_share = weigh(std::exp(lo), &weighed);
    weights_ = std::move(weighed);
  }

  const Particle estimate = Estimate();
  estimates_ = {last, estimate};
  step.pose = HeadPose(estimate.rotation, estimate.centre);
  std::vector<double> ncc;
  LogLikelihood(estimate, views, band, frame.masks, &ncc);
  double ncc_sum = 0.0;
  int ncc_views = 0;
  for (double v : ncc) {
    if (!std::isnan(v)) ncc_sum += v, ++ncc_views;
  }
  step.confidence = ncc_views > 0 ? std::clamp(ncc_sum / ncc_views, 0.0, 1.0) : 0.0;

  if (step.ess_share < options_.resample_ess_share) {
    Resample();
    step.resampled = true;
  }

  // Re-anchor when too few samples still face a camera that saw them.
  int facing = 0;
  const Eigen::Matrix3d r = estimate.rotation.toRotationMatrix();
  for (const Sample& s : samples_) {
    const Eigen::Vector3d out = r * (s.in_head - proxy_.centre_m).normalized();
    const Eigen::Vector3d x = r * s.in_head + estimate.centre;
    for (size_t c = 0; c < cameras_.size(); ++c) {
      if (!std::isnan(s.reference[c]) &&
          out.dot((cameras_[c].Center() - x).normalized()) >= kFacingCos) {
        ++facing;
        break;
      }
    }
  }
  if (facing < options_.reanchor_share * static_cast<double>(samples_.size()) &&
      Anchor(frame, band, *step.pose)) {
    step.anchored = true;
    step.samples = static_cast<int>(samples_.size());
  }
  return step;
}

std::string HeadTracker::SaveState() const {
  internal::StateWriter w;
  w.Put(kStateMagic);
  w.Put(kStateVersion);
  const auto put_particle = [&](const Particle& p) {
    for (int k = 0; k < 4; ++k) w.Put(p.rotation.coeffs()[k]);
    for (int k = 0; k < 3; ++k) w.Put(p.centre[k]);
    for (int k = 0; k < 3; ++k) w.Put(p.angular_velocity[k]);
    for (int k = 0; k < 3; ++k) w.Put(p.velocity[k]);
  };
  w.Put<uint64_t>(samples_.size());
  for (const Sample& s : samples_) {
    for (int k = 0; k < 3; ++k) w.Put(s.in_head[k]);
    w.PutVector(s.reference);
  }
  for (int k = 0; k < 3; ++k) w.Put(proxy_.centre_m[k]);
  for (int k = 0; k < 9; ++k) w.Put(proxy_.axes.data()[k]);
  for (int k = 0; k < 3; ++k) w.Put(proxy_.semi_axes_m[k]);
  w.Put<uint64_t>(particles_.size());
  for (const Particle& p : particles_) put_particle(p);
  w.PutVector(weights_);
  w.Put<uint64_t>(estimates_.size());
  for (const Particle& p : estimates_) put_particle(p);
  std::ostringstream rng;
  rng << random_;
  w.PutString(rng.str());
  return w.bytes();
}

void HeadTracker::LoadState(const std::string& bytes, const std::string& source) {
  internal::StateReader r(bytes, source);
  if (r.Get<uint32_t>() != kStateMagic) throw FormatError(source, "not a head tracker state");
  if (const uint32_t v = r.Get<uint32_t>(); v != kStateVersion) {
    throw FormatError(source, "head tracker state version " + std::to_string(v) + ", expected " +
                                  std::to_string(kStateVersion));
  }
  const auto get_particle = [&]() {
    Particle p;
    for (int k = 0; k < 4; ++k) p.rotation.coeffs()[k] = r.Get<double>();
    for (int k = 0; k < 3; ++k) p.centre[k] = r.Get<double>();
    for (int k = 0; k < 3; ++k) p.angular_velocity[k] = r.Get<double>();
    for (int k = 0; k < 3; ++k) p.velocity[k] = r.Get<double>();
    return p;
  };
  const auto count = [&](uint64_t max) {
    const uint64_t n = r.Get<uint64_t>();
    if (n > max) throw FormatError(source, "head tracker state is corrupt (bad count)");
    return n;
  };
  std::vector<Sample> samples(count(bytes.size()));
  for (Sample& s : samples) {
    for (int k = 0; k < 3; ++k) s.in_head[k] = r.Get<double>();
    s.reference = r.GetVector<float>();
    if (s.reference.size() != cameras_.size())
      throw FormatError(source, "head tracker state is for another rig");
  }
  HeadProxy proxy;
  for (int k = 0; k < 3; ++k) proxy.centre_m[k] = r.Get<double>();
  for (int k = 0; k < 9; ++k) proxy.axes.data()[k] = r.Get<double>();
  for (int k = 0; k < 3; ++k) proxy.semi_axes_m[k] = r.Get<double>();
  std::vector<Particle> particles(count(bytes.size()));
  for (Particle& p : particles) p = get_particle();
  std::vector<double> weights = r.GetVector<double>();
  std::vector<Particle> estimates(count(2));
  for (Particle& p : estimates) p = get_particle();
  std::istringstream rng(r.GetString());
  std::mt19937_64 random;
  rng >> random;
  if (weights.size() != particles.size() || (!samples.empty() && estimates.size() != 2) ||
      rng.fail()) {
    throw FormatError(source, "head tracker state is corrupt");
  }
  samples_ = std::move(samples);
  proxy_ = proxy;
  particles_ = std::move(particles);
  weights_ = std::move(weights);
  estimates_ = std::move(estimates);
  random_ = random;
}

}  // namespace hair4d
