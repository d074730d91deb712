#include "core/stereo/ncc_cost.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>
#include <thread>

#include "core/orientation/orientation_field.h"
#include "core/stereo/internal/sweep_geometry.h"
#include "core/stereo/label_range.h"
#include "core/util/error.h"

namespace hair4d {
namespace {

using internal::NearestPixel;
using internal::SweepView;

void Require(bool ok, const std::string& field, double value, const std::string& rule) {
  RequireOption(ok, "NccCostOptions", field, value, rule);
}

cv::Mat BinaryMask(const std::vector<cv::Mat>& masks, size_t i, const Camera& camera) {
  if (masks.empty() || masks[i].empty()) {
    return cv::Mat(camera.height, camera.width, CV_8U, cv::Scalar(255));
  }
  if (masks[i].type() != CV_8UC1 || masks[i].cols != camera.width ||
      masks[i].rows != camera.height) {
    throw MismatchError("NCC mask " + std::to_string(i),
                        "expected CV_8UC1 " + std::to_string(camera.width) + "x" +
                            std::to_string(camera.height));
  }
  cv::Mat binary;
  cv::compare(masks[i], 0, binary, cv::CMP_GT);
  return binary;
}

}  // namespace

void NccCostOptions::Validate() const {
  Require(window_radius_px >= 1 && window_radius_px <= 15, "window_radius_px", window_radius_px,
          "must be in [1, 15]");
  Require(min_variance >= 0 && min_variance <= 1, "min_variance", min_variance,
          "must be in [0, 1]");
  Require(views_kept >= 1 && views_kept <= 16, "views_kept", views_kept, "must be in [1, 16]");
  Require(num_threads >= 1 && num_threads <= 64, "num_threads", num_threads, "must be in [1, 64]");
}

MatchingCost ComputeNccCost(const std::vector<Camera>& cameras, const std::vector<cv::Mat>& images,
                            const std::vector<cv::Mat>& masks, int reference,
                            const DepthLabels& labels, const NccCostOptions& options) {
  options.Validate();
  const int num_cameras = static_cast<int>(cameras.size());
  if (images.size() != cameras.size() || (!masks.empty() && masks.size() != cameras.size())) {
    throw MismatchError("NCC cost", std::to_string(images.size()) + " images and " +
                                        std::to_string(masks.size()) + " masks for " +
                                        std::to_string(cameras.size()) + " cameras");
  }
  const std::vector<int> adjacent = AdjacentViews(num_cameras, reference, options.adjacent_views);
  std::vector<cv::Mat> grey(num_cameras), mask(num_cameras);
  for (int i = 0; i < num_cameras; ++i) {
    if (i != reference && std::find(adjacent.begin(), adjacent.end(), i) == adjacent.end()) {
      continue;
    }
    grey[i] = GreyImage(images[i]);
    if (grey[i].cols != cameras[i].width || grey[i].rows != cameras[i].height) {
      throw MismatchError("NCC image " + std::to_string(i),
                          "expected " + std::to_string(cameras[i].width) + "x" +
                              std::to_string(cameras[i].height));
    }
    mask[i] = BinaryMask(masks, i, cameras[i]);
  }
  if (labels.count < 1 || !(labels.depth_min_m > 0)) {
    throw MismatchError("depth labels", "need count >= 1 and depth_min_m > 0");
  }

  const Camera& ref = cameras[reference];
  const int width = ref.width, height = ref.height;
  const int num_views = static_cast<int>(adjacent.size());
  const int views_kept = std::min(options.views_kept, num_views);
  const cv::Size window(2 * options.window_radius_px + 1, 2 * options.window_radius_px + 1);
  const float min_variance = static_cast<float>(options.min_variance);

  // Reference window statistics.
  const cv::Mat& ref_grey = grey[reference];
  cv::Mat ref_mean, ref_sq_mean, ref_var;
  cv::boxFilter(ref_grey, ref_mean, CV_32F, window);
  cv::boxFilter(ref_grey.mul(ref_grey), ref_sq_mean, CV_32F, window);
  ref_var = ref_sq_mean - ref_mean.mul(ref_mean);

  // Ray directions in each adjacent camera, per reference pixel: [(v * H + y) * W + x].
  std::vector<SweepView> views;
  for (int j : adjacent) views.emplace_back(ref, cameras[j]);
  const size_t num_pixels = static_cast<size_t>(width) * height;
  std::vector<Eigen::Vector3f> dir(num_pixels * num_views);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const Eigen::Vector2d n = ref.Normalize(Eigen::Vector2d(x, y));
      const Eigen::Vector3d ray(n.x(), n.y(), 1.0);
      for (int v = 0; v < num_views; ++v) {
        dir[v * num_pixels + static_cast<size_t>(y) * width + x] =
            (views[v].rotation * ray).cast<float>();
      }
    }
  }

  MatchingCost result;
  result.volume = CostVolume(width, height, labels.count, 0.0f);
  result.valid = mask[reference].clone();
  const cv::Mat& ref_mask = result.valid;

  const int num_threads = std::max(1, std::min(options.num_threads, labels.count));
  auto worker = [&](int t) {
    std::vector<cv::Mat> view_cost(num_views);
    cv::Mat warped(height, width, CV_32F), inside(height, width, CV_8U);
    cv::Mat warped_mean, warped_sq_mean, cross_mean;
    std::vector<float> costs(num_views), weights(num_views, 1.0f);
    for (int k = t; k < labels.count; k += num_threads) {
      const double u = 1.0 / labels.Depth(k);
      for (int v = 0; v < num_views; ++v) {
        const SweepView& view = views[v];
        const cv::Mat& image = grey[adjacent[v]];
        const cv::Mat& view_mask = mask[adjacent[v]];
        for (int y = 0; y < height; ++y) {
          float* out = warped.ptr<float>(y);
          uchar* in = inside.ptr<uchar>(y);
          const Eigen::Vector3f* d = &dir[v * num_pixels + static_cast<size_t>(y) * width];
          for (int x = 0; x < width; ++x) {
            double px, py;
            in[x] = 0;
            out[x] = 0;
            if (!view.Project(u * view.origin.x() + d[x].x(), u * view.origin.y() + d[x].y(),
                              u * view.origin.z() + d[x].z(), &px, &py) ||
                !view.camera->InImage(Eigen::Vector2d(px, py))) {
              continue;
            }
            in[x] = view_mask.at<uchar>(NearestPixel(py), NearestPixel(px));
            // Bilinear on the grey image, clamped at the border.
            const float cx = std::clamp(static_cast<float>(px), 0.0f, image.cols - 1.0f);
            const float cy = std::clamp(static_cast<float>(py), 0.0f, image.rows - 1.0f);
            const int x0 = std::min(static_cast<int>(cx), std::max(image.cols - 2, 0));
            const int y0 = std::min(static_cast<int>(cy), std::max(image.rows - 2, 0));
            const int x1 = std::min(x0 + 1, image.cols - 1), y1 = std::min(y0 + 1, image.rows - 1);
            const float fx = cx - x0, fy = cy - y0;
            const float* r0 = image.ptr<float>(y0);
            const float* r1 = image.ptr<float>(y1);
            const float top = r0[x0] + fx * (r0[x1] - r0[x0]);
            const float bottom = r1[x0] + fx * (r1[x1] - r1[x0]);
            out[x] = top + fy * (bottom - top);
          }
        }
        cv::boxFilter(warped, warped_mean, CV_32F, window);
        cv::boxFilter(warped.mul(warped), warped_sq_mean, CV_32F, window);
        cv::boxFilter(warped.mul(ref_grey), cross_mean, CV_32F, window);
        cv::Mat& c = view_cost[v];
        c.create(height, width, CV_32F);
        for (int y = 0; y < height; ++y) {
          const float* wm = warped_mean.ptr<float>(y);
          const float* wsq = warped_sq_mean.ptr<float>(y);
          const float* cm = cross_mean.ptr<float>(y);
          const float* rm = ref_mean.ptr<float>(y);
          const float* rv = ref_var.ptr<float>(y);
          const uchar* in = inside.ptr<uchar>(y);
          float* out = c.ptr<float>(y);
          for (int x = 0; x < width; ++x) {
            const float var_w = wsq[x] - wm[x] * wm[x];
            if (!in[x] || var_w < min_variance || rv[x] < min_variance) {
              out[x] = 1.0f;
              continue;
            }
            const float ncc = (cm[x] - rm[x] * wm[x]) / std::sqrt(var_w * rv[x]);
            out[x] = std::clamp(0.5f * (1.0f - ncc), 0.0f, 1.0f);
          }
        }
      }
      cv::Mat slice = result.volume.Slice(k);
      for (int y = 0; y < height; ++y) {
        const uchar* m = ref_mask.ptr<uchar>(y);
        float* out = slice.ptr<float>(y);
        for (int x = 0; x < width; ++x) {
          if (!m[x]) continue;
          for (int v = 0; v < num_views; ++v) {
            costs[v] = view_cost[v].at<float>(y, x);
            weights[v] = 1.0f;
          }
          out[x] = internal::BestViewsMean(costs.data(), weights.data(), num_views, views_kept);
        }
      }
    }
  };
  if (num_threads == 1) {
    worker(0);
  } else {
    std::vector<std::thread> threads;
    for (int t = 0; t < num_threads; ++t) threads.emplace_back(worker, t);
    for (auto& thread : threads) thread.join();
  }
  return result;
}

}  // namespace hair4d
