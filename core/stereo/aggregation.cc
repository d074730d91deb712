#include "core/stereo/aggregation.h"

#include <algorithm>
#include <cassert>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "core/util/error.h"

namespace hair4d {
namespace {

void Require(bool ok, const std::string& field, double value, const std::string& rule) {
  if (ok) return;
  std::ostringstream value_text;
  value_text << value;
  throw OptionsError("AggregationOptions." + field,
                     "value " + value_text.str() + " violates rule: " + rule);
}

void CheckPlane(const cv::Mat& plane, const std::string& name, int width, int height, int type) {
  if (plane.cols != width || plane.rows != height || plane.type() != type) {
    throw MismatchError("aggregation " + name,
                        "expected " + std::to_string(width) + "x" + std::to_string(height) +
                            " of type " + std::to_string(type) + ", got " +
                            std::to_string(plane.cols) + "x" + std::to_string(plane.rows) +
                            " of type " + std::to_string(plane.type()));
  }
}

// Unnormalised box sum over the (2r+1)² window, zero outside the image.
void BoxSum(const cv::Mat& src, int radius, cv::Mat* dst) {
  cv::boxFilter(src, *dst, CV_32F, cv::Size(2 * radius + 1, 2 * radius + 1), cv::Point(-1, -1),
                false, cv::BORDER_CONSTANT);
}

template <typename Fn>
void ForEachLabel(int num_labels, int num_threads, Fn fn) {
  num_threads = std::max(1, std::min(num_threads, num_labels));
  auto worker = [&](int t) {
    for (int k = t; k < num_labels; k += num_threads) fn(t, k);
  };
  if (num_threads == 1) {
    worker(0);
    return;
  }
  std::vector<std::thread> threads;
  for (int t = 0; t < num_threads; ++t) threads.emplace_back(worker, t);
  for (auto& thread : threads) thread.join();
}

}  // namespace

void AggregationOptions::Validate() const {
  Require(radius_px >= 1 && radius_px <= 64, "radius_px", radius_px, "must be in [1, 64]");
  Require(epsilon > 0 && epsilon <= 10, "epsilon", epsilon, "must be in (0, 10]");
  Require(num_threads >= 1 && num_threads <= 64, "num_threads", num_threads, "must be in [1, 64]");
}

void AggregateCost(const cv::Mat& guide_re, const cv::Mat& guide_im, const cv::Mat& mask,
                   const AggregationOptions& options, CostVolume* cost) {
  options.Validate();
  assert(cost != nullptr);
  if (options.method == AggregationMethod::kNone) return;
  const int w = cost->width(), h = cost->height(), r = options.radius_px;
  const bool guided = options.method == AggregationMethod::kGuided;
  if (guided) {
    CheckPlane(guide_re, "guide_re", w, h, CV_32FC1);
    CheckPlane(guide_im, "guide_im", w, h, CV_32FC1);
  }
  cv::Mat m;  // CV_32F, 1 = valid
  if (mask.empty()) {
    m = cv::Mat(h, w, CV_32F, cv::Scalar(1));
  } else {
    CheckPlane(mask, "mask", w, h, CV_8UC1);
    cv::Mat binary;
    cv::compare(mask, 0, binary, cv::CMP_GT);
    binary.convertTo(m, CV_32F, 1.0 / 255.0);
  }
  // 1 / (mask count in the box), 0 where the box holds no mask pixel.
  cv::Mat count, inv_count(h, w, CV_32F);
  BoxSum(m, r, &count);
  for (int y = 0; y < h; ++y) {
    const float* c = count.ptr<float>(y);
    float* ic = inv_count.ptr<float>(y);
    for (int x = 0; x < w; ++x) ic[x] = c[x] > 0.5f ? 1.0f / c[x] : 0.0f;
  }
  const cv::Mat mask_u8 = m > 0.5f;  // pixels whose cost is replaced
  cv::Mat update = mask_u8 & (count > 0.5f);

  // Per-frame guide statistics.
  cv::Mat mg1, mg2;                       // masked guide
  cv::Mat mu1, mu2, inv11, inv12, inv22;  // μ and (Σ + εI)⁻¹
  if (guided) {
    mg1 = m.mul(guide_re);
    mg2 = m.mul(guide_im);
    cv::Mat s1, s2, s11, s12, s22;
    BoxSum(mg1, r, &s1);
    BoxSum(mg2, r, &s2);
    BoxSum(mg1.mul(guide_re), r, &s11);
    BoxSum(mg1.mul(guide_im), r, &s12);
    BoxSum(mg2.mul(guide_im), r, &s22);
    mu1 = s1.mul(inv_count);
    mu2 = s2.mul(inv_count);
    inv11.create(h, w, CV_32F);
    inv12.create(h, w, CV_32F);
    inv22.create(h, w, CV_32F);
    const float eps = static_cast<float>(options.epsilon);
    for (int y = 0; y < h; ++y) {
      const float* ic = inv_count.ptr<float>(y);
      for (int x = 0; x < w; ++x) {
        const float a1 = mu1.at<float>(y, x), a2 = mu2.at<float>(y, x);
        const float v11 = s11.at<float>(y, x) * ic[x] - a1 * a1 + eps;
        const float v12 = s12.at<float>(y, x) * ic[x] - a1 * a2;
        const float v22 = s22.at<float>(y, x) * ic[x] - a2 * a2 + eps;
        const float det = v11 * v22 - v12 * v12;
        const float inv_det = det > 0 ? 1.0f / det : 0.0f;
        inv11.at<float>(y, x) = v22 * inv_det;
        inv12.at<float>(y, x) = -v12 * inv_det;
        inv22.at<float>(y, x) = v11 * inv_det;
      }
    }
  }

  const int num_threads = std::min(options.num_threads, cost->num_labels());
  struct Buffers {
    cv::Mat mc, sc, sg1c, sg2c, a1, a2, b, sa1, sa2, sb;
  };
  std::vector<Buffers> buffers(std::max(1, num_threads));
  ForEachLabel(cost->num_labels(), num_threads, [&](int t, int k) {
    Buffers& buf = buffers[t];
    cv::Mat slice = cost->Slice(k);
    cv::multiply(slice, m, buf.mc);
    BoxSum(buf.mc, r, &buf.sc);
    if (!guided) {
      cv::multiply(buf.sc, inv_count, buf.sc);
      buf.sc.copyTo(slice, update);
      return;
    }
    cv::multiply(buf.mc, guide_re, buf.a1);
    cv::multiply(buf.mc, guide_im, buf.a2);
    BoxSum(buf.a1, r, &buf.sg1c);
    BoxSum(buf.a2, r, &buf.sg2c);
    buf.a1.create(h, w, CV_32F);
    buf.a2.create(h, w, CV_32F);
    buf.b.create(h, w, CV_32F);
    for (int y = 0; y < h; ++y) {
      const float* ic = inv_count.ptr<float>(y);
      const float* sc = buf.sc.ptr<float>(y);
      const float* s1c = buf.sg1c.ptr<float>(y);
      const float* s2c = buf.sg2c.ptr<float>(y);
      const float* u1 = mu1.ptr<float>(y);
      const float* u2 = mu2.ptr<float>(y);
      const float* i11 = inv11.ptr<float>(y);
      const float* i12 = inv12.ptr<float>(y);
      const float* i22 = inv22.ptr<float>(y);
      const float* mm = m.ptr<float>(y);
      float* a1 = buf.a1.ptr<float>(y);
      float* a2 = buf.a2.ptr<float>(y);
      float* b = buf.b.ptr<float>(y);
      for (int x = 0; x < w; ++x) {
        const float mean_c = sc[x] * ic[x];
        const float cov1 = s1c[x] * ic[x] - u1[x] * mean_c;
        const float cov2 = s2c[x] * ic[x] - u2[x] * mean_c;
        const float ca1 = i11[x] * cov1 + i12[x] * cov2;
        const float ca2 = i12[x] * cov1 + i22[x] * cov2;
        // Masked for the second box pass: only mask pixels' (a, b) are averaged.
        a1[x] = mm[x] * ca1;
        a2[x] = mm[x] * ca2;
        b[x] = mm[x] * (mean_c - ca1 * u1[x] - ca2 * u2[x]);
      }
    }
    BoxSum(buf.a1, r, &buf.sa1);
    BoxSum(buf.a2, r, &buf.sa2);
    BoxSum(buf.b, r, &buf.sb);
    for (int y = 0; y < h; ++y) {
      const float* ic = inv_count.ptr<float>(y);
      const float* g1 = guide_re.ptr<float>(y);
      const float* g2 = guide_im.ptr<float>(y);
      const float* sa1 = buf.sa1.ptr<float>(y);
      const float* sa2 = buf.sa2.ptr<float>(y);
      const float* sb = buf.sb.ptr<float>(y);
      const uchar* up = update.ptr<uchar>(y);
      float* out = slice.ptr<float>(y);
      for (int x = 0; x < w; ++x) {
        if (up[x]) out[x] = (sa1[x] * g1[x] + sa2[x] * g2[x] + sb[x]) * ic[x];
      }
    }
  });
}

}  // namespace hair4d
