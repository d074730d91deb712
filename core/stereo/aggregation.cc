#include "core/stereo/aggregation.h"

#include <algorithm>
#include <cassert>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "core/util/error.h"
#include "core/util/parallel_for.h"

namespace hair4d {
namespace {

void Require(bool ok, const std::string& field, double value, const std::string& rule) {
  RequireOption(ok, "AggregationOptions", field, value, rule);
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

// Unnormalised box sum over the (2r+1)² window, zero outside `src` (a whole
// image, or a region whose outer `radius` pixels are then not exact).
void BoxSum(const cv::Mat& src, int radius, cv::Mat* dst) {
  cv::boxFilter(src, *dst, CV_32F, cv::Size(2 * radius + 1, 2 * radius + 1), cv::Point(-1, -1),
                false, cv::BORDER_CONSTANT | cv::BORDER_ISOLATED);
}

// Rows per strip of the band's work regions.
constexpr int kStripRows = 32;

// Per label, the rectangles to filter: the whole image without a band; with one,
// per strip of kStripRows rows, the column span of the mask pixels whose band
// holds the label.
std::vector<std::vector<cv::Rect>> WorkRegions(const LabelBand& band, const cv::Mat& mask_u8,
                                               int width, int height, int num_labels) {
  std::vector<std::vector<cv::Rect>> regions(num_labels);
  if (band.empty()) {
    for (auto& r : regions) r.push_back(cv::Rect(0, 0, width, height));
    return regions;
  }
  CheckPlane(band.lo, "band.lo", width, height, band.lo.type());
  CheckPlane(band.hi, "band.hi", width, height, band.lo.type());
  cv::Mat lo, hi;
  band.lo.convertTo(lo, CV_32S);
  band.hi.convertTo(hi, CV_32S);
  std::vector<int> x_min(num_labels), x_max(num_labels);
  for (int y0 = 0; y0 < height; y0 += kStripRows) {
    const int y1 = std::min(height, y0 + kStripRows);
    std::fill(x_min.begin(), x_min.end(), width);
    std::fill(x_max.begin(), x_max.end(), -1);
    for (int y = y0; y < y1; ++y) {
      const uchar* m = mask_u8.ptr<uchar>(y);
      const int* l = lo.ptr<int>(y);
      const int* u = hi.ptr<int>(y);
      for (int x = 0; x < width; ++x) {
        if (!m[x]) continue;
        for (int k = std::max(0, l[x]); k <= std::min(num_labels - 1, u[x]); ++k) {
          x_min[k] = std::min(x_min[k], x);
          x_max[k] = std::max(x_max[k], x);
        }
      }
    }
    for (int k = 0; k < num_labels; ++k) {
      if (x_max[k] >= x_min[k])
        regions[k].push_back(cv::Rect(x_min[k], y0, x_max[k] - x_min[k] + 1, y1 - y0));
    }
  }
  return regions;
}

cv::Rect Pad(const cv::Rect& r, int by, int width, int height) {
  return cv::Rect(r.x - by, r.y - by, r.width + 2 * by, r.height + 2 * by) &
         cv::Rect(0, 0, width, height);
}

}  // namespace

void AggregationOptions::Validate() const {
  Require(radius_px >= 1 && radius_px <= 64, "radius_px", radius_px, "must be in [1, 64]");
  Require(epsilon > 0 && epsilon <= 10, "epsilon", epsilon, "must be in (0, 10]");
  Require(num_threads >= 1 && num_threads <= 64, "num_threads", num_threads, "must be in [1, 64]");
}

void AggregateCost(const cv::Mat& guide_re, const cv::Mat& guide_im, const cv::Mat& mask,
                   const AggregationOptions& options, CostVolume* cost, const LabelBand& band) {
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

  const std::vector<std::vector<cv::Rect>> regions =
      WorkRegions(band, mask_u8, w, h, cost->num_labels());
  struct Buffers {
    cv::Mat mc, sc, sg1c, sg2c, a1, a2, b, sa1, sa2, sb, out;
  };
  // One set per worker; labels interleave over the workers (a band's labels come in runs).
  std::vector<Buffers> buffers(NumWorkers(cost->num_labels(), options.num_threads));
  for (Buffers& buf : buffers) {
    for (cv::Mat* mat : {&buf.mc, &buf.sc, &buf.sg1c, &buf.sg2c, &buf.a1, &buf.a2, &buf.b, &buf.sa1,
                         &buf.sa2, &buf.sb, &buf.out}) {
      mat->create(h, w, CV_32F);
    }
  }
  // One region R of slice k: the inputs over R padded by 2r, the first box pass
  // (exact on R padded by r), the coefficients there, the second pass (exact on R),
  // into buf.out (the slice is read by the next region's padding, so it is only
  // written once every region of the label is done).
  auto filter_region = [&](Buffers& buf, const cv::Mat& slice, const cv::Rect& region) {
    const cv::Rect outer = Pad(region, guided ? 2 * r : r, w, h);
    const cv::Rect inner = guided ? Pad(region, r, w, h) : region;
    cv::Mat mc = buf.mc(outer), sc = buf.sc(outer);
    cv::multiply(slice(outer), m(outer), mc);
    BoxSum(mc, r, &sc);
    if (!guided) {
      cv::Mat out = buf.out(region);
      cv::multiply(buf.sc(region), inv_count(region), out);
      return;
    }
    cv::Mat a1 = buf.a1(outer), a2 = buf.a2(outer), sg1c = buf.sg1c(outer), sg2c = buf.sg2c(outer);
    cv::multiply(mc, guide_re(outer), a1);
    cv::multiply(mc, guide_im(outer), a2);
    BoxSum(a1, r, &sg1c);
    BoxSum(a2, r, &sg2c);
    for (int y = inner.y; y < inner.y + inner.height; ++y) {
      const float* ic = inv_count.ptr<float>(y);
      const float* sc_row = buf.sc.ptr<float>(y);
      const float* s1c = buf.sg1c.ptr<float>(y);
      const float* s2c = buf.sg2c.ptr<float>(y);
      const float* u1 = mu1.ptr<float>(y);
      const float* u2 = mu2.ptr<float>(y);
      const float* i11 = inv11.ptr<float>(y);
      const float* i12 = inv12.ptr<float>(y);
      const float* i22 = inv22.ptr<float>(y);
      const float* mm = m.ptr<float>(y);
      float* a1_row = buf.a1.ptr<float>(y);
      float* a2_row = buf.a2.ptr<float>(y);
      float* b_row = buf.b.ptr<float>(y);
      for (int x = inner.x; x < inner.x + inner.width; ++x) {
        const float mean_c = sc_row[x] * ic[x];
        const float cov1 = s1c[x] * ic[x] - u1[x] * mean_c;
        const float cov2 = s2c[x] * ic[x] - u2[x] * mean_c;
        const float ca1 = i11[x] * cov1 + i12[x] * cov2;
        const float ca2 = i12[x] * cov1 + i22[x] * cov2;
        // Masked for the second box pass: only mask pixels' (a, b) are averaged.
        a1_row[x] = mm[x] * ca1;
        a2_row[x] = mm[x] * ca2;
        b_row[x] = mm[x] * (mean_c - ca1 * u1[x] - ca2 * u2[x]);
      }
    }
    cv::Mat sa1 = buf.sa1(inner), sa2 = buf.sa2(inner), sb = buf.sb(inner);
    BoxSum(buf.a1(inner), r, &sa1);
    BoxSum(buf.a2(inner), r, &sa2);
    BoxSum(buf.b(inner), r, &sb);
    for (int y = region.y; y < region.y + region.height; ++y) {
      const float* ic = inv_count.ptr<float>(y);
      const float* g1 = guide_re.ptr<float>(y);
      const float* g2 = guide_im.ptr<float>(y);
      const float* sa1_row = buf.sa1.ptr<float>(y);
      const float* sa2_row = buf.sa2.ptr<float>(y);
      const float* sb_row = buf.sb.ptr<float>(y);
      float* out = buf.out.ptr<float>(y);
      for (int x = region.x; x < region.x + region.width; ++x) {
        out[x] = (sa1_row[x] * g1[x] + sa2_row[x] * g2[x] + sb_row[x]) * ic[x];
      }
    }
  };
  auto filter_labels = [&](const WorkerShare& labels) {
    Buffers& buf = buffers[labels.worker()];
    for (const int k : labels) {
      if (regions[k].empty()) continue;
      cv::Mat slice = cost->Slice(k);
      for (const cv::Rect& region : regions[k]) filter_region(buf, slice, region);
      for (const cv::Rect& region : regions[k]) {
        buf.out(region).copyTo(slice(region), update(region));
      }
    }
  };
  ParallelFor(0, cost->num_labels(), options.num_threads, Split::kInterleaved, filter_labels);
}

}  // namespace hair4d
