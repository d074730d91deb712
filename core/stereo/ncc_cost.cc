#include "core/stereo/ncc_cost.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>

#include "core/orientation/orientation_field.h"
#include "core/stereo/internal/sweep_geometry.h"
#include "core/stereo/label_range.h"
#include "core/util/error.h"
#include "core/util/parallel_for.h"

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
    throw MismatchError(
        "NCC mask " + std::to_string(i),
        "expected CV_8UC1 " + std::to_string(camera.width) + "x" + std::to_string(camera.height));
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
                            const DepthLabels& labels, const NccCostOptions& options,
                            const LabelBand& band) {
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
      throw MismatchError(
          "NCC image " + std::to_string(i),
          "expected " + std::to_string(cameras[i].width) + "x" + std::to_string(cameras[i].height));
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

  const LabelBand int_band = IntegerBand(band, width, height);
  const cv::Mat& band_lo = int_band.lo;  // CV_32S, or empty for the full range
  const cv::Mat& band_hi = int_band.hi;

  MatchingCost result;
  result.volume = CostVolume(width, height, labels.count, band.empty() ? 0.0f : 1.0f);
  result.valid = mask[reference].clone();
  const cv::Mat& ref_mask = result.valid;

  // Label span of each row and each column over the reference mask: the pixels that
  // need label k lie in the rows and columns whose span holds k. Per label, only that
  // box (grown by the window radius) is warped and filtered.
  std::vector<int> row_lo(height, labels.count), row_hi(height, -1);
  std::vector<int> col_lo(width, labels.count), col_hi(width, -1);
  for (int y = 0; y < height; ++y) {
    const uchar* m = ref_mask.ptr<uchar>(y);
    for (int x = 0; x < width; ++x) {
      if (!m[x]) continue;
      const int lo = band_lo.empty() ? 0 : std::max(0, band_lo.at<int>(y, x));
      const int hi =
          band_hi.empty() ? labels.count - 1 : std::min(labels.count - 1, band_hi.at<int>(y, x));
      if (lo > hi) continue;
      row_lo[y] = std::min(row_lo[y], lo);
      row_hi[y] = std::max(row_hi[y], hi);
      col_lo[x] = std::min(col_lo[x], lo);
      col_hi[x] = std::max(col_hi[x], hi);
    }
  }
  const int r = options.window_radius_px;

  // Labels interleave over the workers (a band's labels come in runs).
  auto worker = [&](const WorkerShare& share) {
    std::vector<cv::Mat> view_cost(num_views);
    cv::Mat warped, inside, needed, warped_mean, warped_sq_mean, cross_mean;
    const cv::Mat window_element = cv::getStructuringElement(cv::MORPH_RECT, window);
    std::vector<float> costs(num_views), weights(num_views, 1.0f);
    for (const int k : share) {
      // Box of the pixels whose band holds k.
      int y0 = height, y1 = -1, x0 = width, x1 = -1;
      for (int y = 0; y < height; ++y) {
        if (row_lo[y] <= k && k <= row_hi[y]) y0 = std::min(y0, y), y1 = y;
      }
      for (int x = 0; x < width; ++x) {
        if (col_lo[x] <= k && k <= col_hi[x]) x0 = std::min(x0, x), x1 = x;
      }
      if (y1 < 0 || x1 < 0) continue;
      // The box grown by the window radius: every window of the box lies in it.
      const cv::Rect roi(cv::Point(std::max(0, x0 - r), std::max(0, y0 - r)),
                         cv::Point(std::min(width, x1 + r + 1), std::min(height, y1 + r + 1)));
      warped.create(roi.height, roi.width, CV_32F);
      inside.create(roi.height, roi.width, CV_8U);
      // The box's pixels some window needs: the pixels whose band holds k, grown by
      // the window radius. Only those are warped (with a band, most of the box is not).
      needed.create(roi.height, roi.width, CV_8U);
      needed.setTo(0);
      for (int y = y0; y <= y1; ++y) {
        const uchar* m = ref_mask.ptr<uchar>(y);
        const int* lo = band_lo.empty() ? nullptr : band_lo.ptr<int>(y);
        const int* hi = band_hi.empty() ? nullptr : band_hi.ptr<int>(y);
        uchar* n = needed.ptr<uchar>(y - roi.y) - roi.x;
        for (int x = x0; x <= x1; ++x) {
          n[x] = m[x] && (lo == nullptr || (k >= lo[x] && k <= hi[x])) ? 1 : 0;
        }
      }
      cv::dilate(needed, needed, window_element);
      const cv::Mat ref_grey_roi = ref_grey(roi);
      const double u = 1.0 / labels.Depth(k);
      for (int v = 0; v < num_views; ++v) {
        const SweepView& view = views[v];
        const cv::Mat& image = grey[adjacent[v]];
        const cv::Mat& view_mask = mask[adjacent[v]];
        for (int yy = 0; yy < roi.height; ++yy) {
          const int y = roi.y + yy;
          float* out = warped.ptr<float>(yy);
          uchar* in = inside.ptr<uchar>(yy);
          const Eigen::Vector3f* d = &dir[v * num_pixels + static_cast<size_t>(y) * width + roi.x];
          const uchar* n = needed.ptr<uchar>(yy);
          for (int xx = 0; xx < roi.width; ++xx) {
            double px, py;
            in[xx] = 0;
            out[xx] = 0;
            if (!n[xx] ||
                !view.Project(u * view.origin.x() + d[xx].x(), u * view.origin.y() + d[xx].y(),
                              u * view.origin.z() + d[xx].z(), &px, &py) ||
                !view.camera->InImage(Eigen::Vector2d(px, py))) {
              continue;
            }
            in[xx] = view_mask.at<uchar>(NearestPixel(py), NearestPixel(px));
            // Bilinear on the grey image, clamped at the border.
            const float cx = std::clamp(static_cast<float>(px), 0.0f, image.cols - 1.0f);
            const float cy = std::clamp(static_cast<float>(py), 0.0f, image.rows - 1.0f);
            const int ix0 = std::min(static_cast<int>(cx), std::max(image.cols - 2, 0));
            const int iy0 = std::min(static_cast<int>(cy), std::max(image.rows - 2, 0));
            const int ix1 = std::min(ix0 + 1, image.cols - 1),
                      iy1 = std::min(iy0 + 1, image.rows - 1);
            const float fx = cx - ix0, fy = cy - iy0;
            const float* r0 = image.ptr<float>(iy0);
            const float* r1 = image.ptr<float>(iy1);
            const float top = r0[ix0] + fx * (r0[ix1] - r0[ix0]);
            const float bottom = r1[ix0] + fx * (r1[ix1] - r1[ix0]);
            out[xx] = top + fy * (bottom - top);
          }
        }
        cv::boxFilter(warped, warped_mean, CV_32F, window);
        cv::boxFilter(warped.mul(warped), warped_sq_mean, CV_32F, window);
        cv::boxFilter(warped.mul(ref_grey_roi), cross_mean, CV_32F, window);
        cv::Mat& c = view_cost[v];
        c.create(roi.height, roi.width, CV_32F);
        for (int yy = 0; yy < roi.height; ++yy) {
          const float* wm = warped_mean.ptr<float>(yy);
          const float* wsq = warped_sq_mean.ptr<float>(yy);
          const float* cm = cross_mean.ptr<float>(yy);
          const float* rm = ref_mean.ptr<float>(roi.y + yy) + roi.x;
          const float* rv = ref_var.ptr<float>(roi.y + yy) + roi.x;
          const uchar* in = inside.ptr<uchar>(yy);
          float* out = c.ptr<float>(yy);
          for (int xx = 0; xx < roi.width; ++xx) {
            const float var_w = wsq[xx] - wm[xx] * wm[xx];
            if (!in[xx] || var_w < min_variance || rv[xx] < min_variance) {
              out[xx] = 1.0f;
              continue;
            }
            const float ncc = (cm[xx] - rm[xx] * wm[xx]) / std::sqrt(var_w * rv[xx]);
            out[xx] = std::clamp(0.5f * (1.0f - ncc), 0.0f, 1.0f);
          }
        }
      }
      cv::Mat slice = result.volume.Slice(k);
      for (int y = y0; y <= y1; ++y) {
        const uchar* m = ref_mask.ptr<uchar>(y);
        const int* lo = band_lo.empty() ? nullptr : band_lo.ptr<int>(y);
        const int* hi = band_hi.empty() ? nullptr : band_hi.ptr<int>(y);
        float* out = slice.ptr<float>(y);
        for (int x = x0; x <= x1; ++x) {
          if (!m[x] || (lo != nullptr && (k < lo[x] || k > hi[x]))) continue;
          for (int v = 0; v < num_views; ++v) {
            costs[v] = view_cost[v].at<float>(y - roi.y, x - roi.x);
            weights[v] = 1.0f;
          }
          out[x] = internal::BestViewsMean(costs.data(), weights.data(), num_views, views_kept);
        }
      }
    }
  };
  ParallelFor(0, labels.count, options.num_threads, Split::kInterleaved, worker);
  return result;
}

}  // namespace hair4d
