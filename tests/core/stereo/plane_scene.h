// Test scene for the stereo data terms: a textured plane z = depth_m in world
// coordinates (fronto-parallel to the reference camera 0, which sits at the
// origin looking along +z), rendered into cameras made with LookAtCamera.
// Rendering intersects each pixel's rays (2×2 supersampled) with the plane and
// samples a texture image bilinearly; the texture covers
// [-half_extent_m, half_extent_m]² of the plane. Deterministic (fixed seeds).
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "core/geometry/camera.h"
#include "core/geometry/rig.h"
#include "core/stereo/depth_map.h"

namespace hair4d::testing {

constexpr double kTexelSize_m = 0.5e-3;
constexpr double kHalfExtent_m = 0.4;

// Bright strand-like curves on a dark background, following a smooth direction
// field that varies over the plane (so orientations differ between regions).
inline cv::Mat StrandTexture(uint64_t seed) {
  const int size = static_cast<int>(2 * kHalfExtent_m / kTexelSize_m);
  cv::Mat texture(size, size, CV_32F, cv::Scalar(0.15));
  cv::RNG rng(seed);
  for (int i = 0; i < 9000; ++i) {
    double s = rng.uniform(0.0, static_cast<double>(size));
    double t = rng.uniform(0.0, static_cast<double>(size));
    const float brightness = static_cast<float>(rng.uniform(0.5, 1.0));
    std::vector<cv::Point> points;
    for (int step = 0; step < 40; ++step) {
      points.emplace_back(cvRound(s), cvRound(t));
      const double u = s * kTexelSize_m, v = t * kTexelSize_m;
      const double theta = 0.8 + 1.3 * std::sin(9 * u + 1.0) * std::cos(7 * v) + 0.6 * v;
      s += 3 * std::cos(theta);
      t += 3 * std::sin(theta);
    }
    cv::polylines(texture, points, false, cv::Scalar(brightness), 3, cv::LINE_AA);
  }
  cv::GaussianBlur(texture, texture, cv::Size(0, 0), 1.0);
  return texture;
}

// Blurred random noise (colour-matching texture).
inline cv::Mat NoiseTexture(uint64_t seed) {
  const int size = static_cast<int>(2 * kHalfExtent_m / kTexelSize_m);
  cv::Mat texture(size, size, CV_32F);
  cv::RNG rng(seed);
  rng.fill(texture, cv::RNG::UNIFORM, 0.0, 1.0);
  cv::GaussianBlur(texture, texture, cv::Size(0, 0), 3.0);
  cv::normalize(texture, texture, 0.0, 1.0, cv::NORM_MINMAX);
  return texture;
}

// Image of the plane z = depth_m in `camera` (CV_32F grey in [0, 1]); pixels
// whose rays miss the textured square are 0.
inline cv::Mat RenderPlane(const Camera& camera, const cv::Mat& texture, double depth_m) {
  cv::Mat image(camera.height, camera.width, CV_32F, cv::Scalar(0));
  const Eigen::Vector3d centre = camera.Center();
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      double sum = 0;
      for (int sy = 0; sy < 2; ++sy) {
        for (int sx = 0; sx < 2; ++sx) {
          const Eigen::Vector2d pixel(x - 0.25 + 0.5 * sx, y - 0.25 + 0.5 * sy);
          const Eigen::Vector3d ray =
              camera.R.transpose() * Eigen::Vector3d((pixel.x() - camera.cx) / camera.fx,
                                                     (pixel.y() - camera.cy) / camera.fy, 1.0);
          if (std::fabs(ray.z()) < 1e-9) continue;
          const double lambda = (depth_m - centre.z()) / ray.z();
          if (lambda <= 0) continue;
          const Eigen::Vector3d point = centre + lambda * ray;
          const float s = static_cast<float>((point.x() + kHalfExtent_m) / kTexelSize_m);
          const float t = static_cast<float>((point.y() + kHalfExtent_m) / kTexelSize_m);
          if (s < 0 || t < 0 || s > texture.cols - 1 || t > texture.rows - 1) continue;
          const int s0 = std::min(static_cast<int>(s), texture.cols - 2);
          const int t0 = std::min(static_cast<int>(t), texture.rows - 2);
          const float fs = s - s0, ft = t - t0;
          const float* row0 = texture.ptr<float>(t0);
          const float* row1 = texture.ptr<float>(t0 + 1);
          sum += (1 - ft) * ((1 - fs) * row0[s0] + fs * row0[s0 + 1]) +
                 ft * ((1 - fs) * row1[s0] + fs * row1[s0 + 1]);
        }
      }
      image.at<float>(y, x) = static_cast<float>(sum / 4);
    }
  }
  return image;
}

// Reference camera 0 at the origin looking along +z; cameras 1 and 2 left and
// right, camera 3 above (off the horizontal line), all looking at the plane
// centre (0, 0, depth_m).
inline std::vector<Camera> PlaneRig(int width, int height, double focal_px, double depth_m,
                                    double baseline_m) {
  const Eigen::Vector3d target(0, 0, depth_m);
  const Eigen::Vector3d up(0, -1, 0);
  return {
      LookAtCamera("ref", width, height, focal_px, Eigen::Vector3d::Zero(),
                   Eigen::Vector3d(0, 0, 1), up),
      LookAtCamera("left", width, height, focal_px, Eigen::Vector3d(-baseline_m, 0, 0), target, up),
      LookAtCamera("right", width, height, focal_px, Eigen::Vector3d(baseline_m, 0, 0.02), target,
                   up),
      LookAtCamera("top", width, height, focal_px,
                   Eigen::Vector3d(0.2 * baseline_m, -0.8 * baseline_m, 0), target, up)};
}

// One frame of the plane rig as FrameStereo takes it: the strand texture rendered
// into every PlaneRig camera as 8-bit BGR, full masks, 100 fps.
struct PlaneFrame {
  Rig rig;
  std::vector<cv::Mat> images;
  std::vector<cv::Mat> masks;
};

inline PlaneFrame RenderPlaneFrame(int width, int height, double focal_px, double depth_m,
                                   double baseline_m, uint64_t texture_seed) {
  PlaneFrame frame;
  frame.rig.frame_rate_hz = 100;
  frame.rig.cameras = PlaneRig(width, height, focal_px, depth_m, baseline_m);
  const cv::Mat texture = StrandTexture(texture_seed);
  for (const Camera& camera : frame.rig.cameras) {
    cv::Mat grey, bgr;
    RenderPlane(camera, texture, depth_m).convertTo(grey, CV_8U, 255.0);
    cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
    frame.images.push_back(bgr);
    frame.masks.push_back(cv::Mat(height, width, CV_8U, cv::Scalar(255)));
  }
  return frame;
}

// `camera` turned about its own optical axis by angle_rad (image content rotates).
inline Camera RolledCamera(const Camera& camera, double angle_rad) {
  Camera rolled = camera;
  const Eigen::Matrix3d roll =
      Eigen::AngleAxisd(angle_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d centre = camera.Center();
  rolled.R = roll * camera.R;
  rolled.t = -rolled.R * centre;
  return rolled;
}

// Share of the valid pixels whose lowest-cost label is within `tolerance` labels
// of `true_label`.
template <typename Volume>
double ShareAtLabel(const Volume& volume, const cv::Mat& valid, int true_label, int tolerance) {
  int hits = 0, total = 0;
  for (int y = 0; y < volume.height(); ++y) {
    for (int x = 0; x < volume.width(); ++x) {
      if (!valid.at<uchar>(y, x)) continue;
      int best = 0;
      for (int k = 1; k < volume.num_labels(); ++k) {
        if (volume.at(k, y, x) < volume.at(best, y, x)) best = k;
      }
      ++total;
      if (std::abs(best - true_label) <= tolerance) ++hits;
    }
  }
  return total > 0 ? static_cast<double>(hits) / total : 0.0;
}

// Depth map of `camera` seeing the plane z = depth_m (depth along the camera's optical
// axis; confidence 1).
inline DepthMap PlaneDepth(const Camera& camera, double depth_m) {
  DepthMap map;
  map.camera = camera;
  map.depth_m = cv::Mat(camera.height, camera.width, CV_32F);
  map.confidence = cv::Mat(camera.height, camera.width, CV_32F, cv::Scalar(1));
  const Eigen::Vector3d centre = camera.Center();
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      const Eigen::Vector3d ray = camera.BackProject(Eigen::Vector2d(x, y), 1.0) - centre;
      const Eigen::Vector3d point = centre + ray * ((depth_m - centre.z()) / ray.z());
      map.depth_m.at<float>(y, x) = static_cast<float>(camera.CamFromWorld(point).z());
    }
  }
  return map;
}

// Share of the pixels of `region` of `map` that keep a depth; expects confidence 0 where
// dropped.
inline double KeptShare(const DepthMap& map, const cv::Rect& region) {
  int kept = 0;
  for (int y = region.y; y < region.br().y; ++y) {
    for (int x = region.x; x < region.br().x; ++x) {
      if (map.Valid(x, y)) {
        ++kept;
      } else {
        EXPECT_EQ(map.confidence.at<float>(y, x), 0.0f);
      }
    }
  }
  return static_cast<double>(kept) / region.area();
}

}  // namespace hair4d::testing
