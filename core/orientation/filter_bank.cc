#include "core/orientation/filter_bank.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>

#include "core/util/error.h"
#include "core/util/parallel_for.h"

namespace hair4d {
namespace {

void Require(bool ok, const std::string& field, double value, const std::string& rule) {
  RequireOption(ok, "FilterBankOptions", field, value, rule);
}

// DFT length for n samples: a multiple of 16 with small factors. OpenCV's
// transforms are markedly faster on such lengths than on cv::getOptimalDFTSize's
// (e.g. 720 vs 675 for 640 + 16 columns: 7.9 vs 12 ms per inverse real DFT).
int DftLength(int n) {
  if (n <= 64) return cv::getOptimalDFTSize(n);
  return 16 * cv::getOptimalDFTSize((n + 15) / 16);
}

// Orientations evaluated together by SteeredMagnitudes (register blocking:
// each basis sample is loaded once for kOrientationBlock accumulators).
constexpr int kOrientationBlock = 6;

// out[k * width + x] = |Σ_b c[k * num_basis + b] · rows[b][x]| for k < kOrientationBlock:
// the hot loop of MaxResponse. Built for AVX2 and for the baseline ISA; the
// loader picks the best the CPU runs.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
__attribute__((target_clones("avx2", "default")))
#endif
void SteeredMagnitudes(const float* c, const float* const* rows, int num_basis, int width,
                       float* __restrict out) {
  constexpr int kChunk = 64;
  float acc[kOrientationBlock][kChunk];
  for (int x0 = 0; x0 < width; x0 += kChunk) {
    const int count = std::min(kChunk, width - x0);
    for (int k = 0; k < kOrientationBlock; ++k) {
      for (int x = 0; x < kChunk; ++x) acc[k][x] = 0.0f;
    }
    for (int b = 0; b < num_basis; ++b) {
      const float* __restrict r = rows[b] + x0;
      float cb[kOrientationBlock];
      for (int k = 0; k < kOrientationBlock; ++k) cb[k] = c[k * num_basis + b];
      if (count == kChunk) {
        for (int x = 0; x < kChunk; ++x) {
          const float v = r[x];
          for (int k = 0; k < kOrientationBlock; ++k) acc[k][x] += cb[k] * v;
        }
      } else {
        for (int x = 0; x < count; ++x) {
          const float v = r[x];
          for (int k = 0; k < kOrientationBlock; ++k) acc[k][x] += cb[k] * v;
        }
      }
    }
    for (int k = 0; k < kOrientationBlock; ++k) {
      for (int x = 0; x < count; ++x) out[k * width + x0 + x] = std::fabs(acc[k][x]);
    }
  }
}

// Running argmax over orientations: `magnitude` = |R_n| of one row. Branch-free
// so that it vectorises; ties keep the lower n.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
__attribute__((target_clones("avx2", "default")))
#endif
void UpdateArgmax(int n, const float* __restrict magnitude, int width, float* __restrict best,
                  int* __restrict index) {
  for (int x = 0; x < width; ++x) {
    const float m = magnitude[x];
    const bool better = m > best[x];
    best[x] = better ? m : best[x];
    index[x] = better ? n : index[x];
  }
}

}  // namespace

void FilterBankOptions::Validate() const {
  Require(num_orientations >= 4 && num_orientations <= 1024, "num_orientations", num_orientations,
          "must be in [4, 1024]");
  Require(sigma_along_px > 0 && sigma_along_px <= 32, "sigma_along_px", sigma_along_px,
          "must be in (0, 32]");
  Require(sigma_across_px > 0 && sigma_across_px <= 32, "sigma_across_px", sigma_across_px,
          "must be in (0, 32]");
  Require(wavelength_px >= 2 && wavelength_px <= 64, "wavelength_px", wavelength_px,
          "must be in [2, 64]");
  Require(dog_sigma_across_px > 0 && dog_sigma_across_px <= 32, "dog_sigma_across_px",
          dog_sigma_across_px, "must be in (0, 32]");
  Require(kernel_size_px >= 3 && kernel_size_px <= 65 && kernel_size_px % 2 == 1, "kernel_size_px",
          kernel_size_px, "must be odd and in [3, 65]");
  Require(steering_tolerance >= 0 && steering_tolerance <= 0.01, "steering_tolerance",
          steering_tolerance, "must be in [0, 0.01]");
  Require(num_threads >= 1 && num_threads <= 64, "num_threads", num_threads, "must be in [1, 64]");
}

cv::Mat MakeOrientedKernel(const FilterBankOptions& options, double theta_rad) {
  const int r = options.kernel_size_px / 2;
  const int size = options.kernel_size_px;
  const double c = std::cos(theta_rad), s = std::sin(theta_rad);
  const bool gabor = options.kernel == FilterKernel::kGabor;
  const double sigma_u = options.sigma_along_px;
  const double sigma_v = gabor ? options.sigma_across_px : options.dog_sigma_across_px;
  cv::Mat envelope(size, size, CV_64F), carrier(size, size, CV_64F);
  for (int i = 0; i < size; ++i) {
    for (int j = 0; j < size; ++j) {
      const double u = j - r, v = i - r;
      const double along = u * c + v * s;
      const double across = -u * s + v * c;
      envelope.at<double>(i, j) = std::exp(
          -(along * along / (2 * sigma_u * sigma_u) + across * across / (2 * sigma_v * sigma_v)));
      carrier.at<double>(i, j) = gabor ? std::cos(2 * M_PI * across / options.wavelength_px)
                                       : 1.0 - across * across / (sigma_v * sigma_v);
    }
  }
  // Zero mean under the envelope: K = g · (carrier - Σ g·carrier / Σ g).
  const double offset = cv::sum(envelope.mul(carrier))[0] / cv::sum(envelope)[0];
  cv::Mat kernel = envelope.mul(carrier - offset);
  kernel /= cv::norm(kernel, cv::NORM_L2);
  cv::Mat kernel32;
  kernel.convertTo(kernel32, CV_32F);
  return kernel32;
}

FilterBank::FilterBank(const FilterBankOptions& options) : options_(options) {
  options_.Validate();
  const int num = options_.num_orientations;
  kernels_.reserve(num);
  for (int n = 0; n < num; ++n) kernels_.push_back(MakeOrientedKernel(options_, Orientation(n)));

  // Angular Fourier series of the bank over φ_n = 2θ_n = 2πn/N:
  // A_m = (1/N) Σ_n K_n e^{-i m φ_n}, for m = 0..N/2 (A_{N-m} = conj(A_m)).
  const int size = options_.kernel_size_px;
  const int max_order = num / 2;
  std::vector<cv::Mat> re(max_order + 1), im(max_order + 1);
  std::vector<double> energy(max_order + 1);  // share of Σ_n |K_n|² carried by ±m
  double total = 0;
  for (int n = 0; n < num; ++n) total += cv::norm(kernels_[n], cv::NORM_L2SQR);
  for (int m = 0; m <= max_order; ++m) {
    re[m] = cv::Mat::zeros(size, size, CV_64F);
    im[m] = cv::Mat::zeros(size, size, CV_64F);
    for (int n = 0; n < num; ++n) {
      const double phi = 2 * M_PI * m * n / num;
      cv::Mat k64;
      kernels_[n].convertTo(k64, CV_64F);
      re[m] += k64 * (std::cos(phi) / num);
      im[m] -= k64 * (std::sin(phi) / num);
    }
    // Parseval: Σ_n |K_n|² = N Σ_m |A_m|²; ±m pairs count twice.
    const bool paired = m > 0 && 2 * m != num;
    energy[m] = num * (paired ? 2.0 : 1.0) *
                (cv::norm(re[m], cv::NORM_L2SQR) + cv::norm(im[m], cv::NORM_L2SQR)) / total;
  }
  double kept = 0;
  steering_order_ = max_order;
  for (int m = 0; m <= max_order; ++m) {
    kept += energy[m];
    if (options_.steering_tolerance > 0 && 1.0 - kept <= options_.steering_tolerance) {
      steering_order_ = m;
      break;
    }
  }
  // Real basis: K̂_n = A_0 + Σ_{0<m<N/2} (2 Re A_m cos mφ_n - 2 Im A_m sin mφ_n)
  //                   [+ A_{N/2} (-1)^n when M = N/2, N even].
  struct Term {
    cv::Mat kernel;
    int m;
    bool sine;
  };
  std::vector<Term> terms;
  for (int m = 0; m <= steering_order_; ++m) {
    const bool paired = m > 0 && 2 * m != num;
    terms.push_back({paired ? cv::Mat(2 * re[m]) : re[m], m, false});
    if (paired) terms.push_back({cv::Mat(-2 * im[m]), m, true});
  }
  const int num_basis = static_cast<int>(terms.size());
  basis_.resize(num_basis);
  steering_coefficients_.resize(static_cast<size_t>(num) * num_basis);
  for (int b = 0; b < num_basis; ++b) {
    terms[b].kernel.convertTo(basis_[b], CV_32F);
    for (int n = 0; n < num; ++n) {
      const double phi = 2 * M_PI * terms[b].m * n / num;
      steering_coefficients_[static_cast<size_t>(n) * num_basis + b] =
          static_cast<float>(terms[b].sine ? std::sin(phi) : std::cos(phi));
    }
  }
  steering_residual_ = std::max(0.0, 1.0 - kept);
}

double FilterBank::Orientation(int n) const { return n * M_PI / options_.num_orientations; }

cv::Mat FilterBank::KernelSpectrum(const cv::Mat& kernel, int dft_width, int dft_height) const {
  const int r = kernel.rows / 2;
  cv::Mat padded = cv::Mat::zeros(dft_height, dft_width, CV_32F);
  // h(t) = K(-t) on the torus, so circular convolution is correlation.
  for (int i = -r; i <= r; ++i) {
    const int row = (-i + dft_height) % dft_height;
    for (int j = -r; j <= r; ++j) {
      const int col = (-j + dft_width) % dft_width;
      padded.at<float>(row, col) = kernel.at<float>(i + r, j + r);
    }
  }
  cv::Mat spectrum;
  cv::dft(padded, spectrum, 0);
  return spectrum;
}

std::shared_ptr<const FilterBank::Spectra> FilterBank::SpectraFor(int width, int height) const {
  std::lock_guard<std::mutex> lock(cache_mutex_);
  auto it = cache_.find({width, height});
  if (it != cache_.end()) return it->second;

  const int r = options_.kernel_size_px / 2;
  auto spectra = std::make_shared<Spectra>();
  spectra->dft_width = DftLength(width + 2 * r);
  spectra->dft_height = DftLength(height + 2 * r);
  const int num_basis = num_basis_kernels();
  spectra->kernels.resize(num_basis);
  ParallelForEach(0, num_basis, options_.num_threads, Split::kInterleaved, [&](int b) {
    spectra->kernels[b] = KernelSpectrum(basis_[b], spectra->dft_width, spectra->dft_height);
  });
  cache_[{width, height}] = spectra;
  return spectra;
}

cv::Mat FilterBank::ImageSpectrum(const cv::Mat& image, const Spectra& spectra) const {
  assert(image.type() == CV_32FC1);
  const int r = options_.kernel_size_px / 2;
  const int w = image.cols, h = image.rows;
  cv::Mat extended;
  cv::copyMakeBorder(image, extended, r, r, r, r, cv::BORDER_REFLECT_101);
  // Extended pixel (y, x), y, x in [-r, size + r), goes to ((y mod H'), (x mod W')).
  cv::Mat padded = cv::Mat::zeros(spectra.dft_height, spectra.dft_width, CV_32F);
  for (int ey = 0; ey < h + 2 * r; ++ey) {
    const int y = ey - r;
    const int row = (y + spectra.dft_height) % spectra.dft_height;
    const float* src = extended.ptr<float>(ey);
    float* dst = padded.ptr<float>(row);
    std::copy(src + r, src + w + 2 * r, dst);              // x in [0, W + r)
    std::copy(src, src + r, dst + spectra.dft_width - r);  // x in [-r, 0)
  }
  cv::Mat spectrum;
  cv::dft(padded, spectrum, 0);
  return spectrum;
}

cv::Mat FilterBank::Apply(const cv::Mat& image, int n) const {
  assert(n >= 0 && n < num_orientations());
  assert(image.type() == CV_32FC1);
  const int r = options_.kernel_size_px / 2;
  Spectra spectra;
  spectra.dft_width = DftLength(image.cols + 2 * r);
  spectra.dft_height = DftLength(image.rows + 2 * r);
  const cv::Mat spectrum = ImageSpectrum(image, spectra);
  cv::Mat product, response;
  cv::mulSpectrums(spectrum, KernelSpectrum(kernels_[n], spectra.dft_width, spectra.dft_height),
                   product, 0);
  cv::dft(product, response, cv::DFT_INVERSE | cv::DFT_SCALE | cv::DFT_REAL_OUTPUT, image.rows);
  return response(cv::Rect(0, 0, image.cols, image.rows)).clone();
}

BankMaxResponse FilterBank::MaxResponse(const cv::Mat& image, const cv::Mat& mask) const {
  assert(image.type() == CV_32FC1);
  const int w = image.cols, h = image.rows;
  if (!mask.empty() && (mask.size() != image.size() || mask.type() != CV_8UC1)) {
    throw MismatchError("filter bank mask",
                        "expected CV_8UC1 " + std::to_string(w) + "x" + std::to_string(h) +
                            ", got " + std::to_string(mask.cols) + "x" + std::to_string(mask.rows) +
                            " of type " + std::to_string(mask.type()));
  }
  const int num = num_orientations();
  const int num_basis = num_basis_kernels();
  const auto spectra = SpectraFor(w, h);
  const cv::Mat spectrum = ImageSpectrum(image, *spectra);

  // 1. The image filtered with each basis kernel (rows [0, h), columns [0, w) valid).
  std::vector<cv::Mat> basis_response(num_basis);
  auto filter_basis = [&](const WorkerShare& basis) {
    cv::Mat product;
    for (const int b : basis) {
      cv::mulSpectrums(spectrum, spectra->kernels[b], product, 0);
      cv::dft(product, basis_response[b], cv::DFT_INVERSE | cv::DFT_SCALE | cv::DFT_REAL_OUTPUT, h);
    }
  };
  ParallelFor(0, num_basis, options_.num_threads, Split::kInterleaved, filter_basis);

  // 2. Per row: the N steered |responses|, their argmax and the neighbours
  // n*-1 and n*+1 (wrapping).
  BankMaxResponse result;
  result.best.create(h, w, CV_32F);
  result.left.create(h, w, CV_32F);
  result.right.create(h, w, CV_32F);
  result.best_index.create(h, w, CV_32S);
  // Coefficients padded with zero rows to a whole number of blocks.
  const int num_padded = (num + kOrientationBlock - 1) / kOrientationBlock * kOrientationBlock;
  std::vector<float> coefficients(static_cast<size_t>(num_padded) * num_basis, 0.0f);
  std::copy(steering_coefficients_.begin(), steering_coefficients_.end(), coefficients.begin());
  auto steer_rows = [&](const WorkerShare& share) {
    std::vector<float> magnitudes(static_cast<size_t>(num_padded) * w);  // [n * w + x], one row
    std::vector<const float*> rows(num_basis);
    for (const int y : share) {
      float* best = result.best.ptr<float>(y);
      float* left = result.left.ptr<float>(y);
      float* right = result.right.ptr<float>(y);
      int* index = result.best_index.ptr<int>(y);
      // The row's stretch [x0, x0 + span) to steer.
      int x0 = 0, span = w;
      if (!mask.empty()) {
        const uchar* m = mask.ptr<uchar>(y);
        int first = 0, last = w - 1;
        while (first < w && !m[first]) ++first;
        while (last >= first && !m[last]) --last;
        x0 = first;
        span = last - first + 1;
        std::fill(best, best + w, 0.0f);
        std::fill(left, left + w, 0.0f);
        std::fill(right, right + w, 0.0f);
        std::fill(index, index + w, 0);
        if (span <= 0) continue;
        best += x0, left += x0, right += x0, index += x0;
      }
      for (int b = 0; b < num_basis; ++b) rows[b] = basis_response[b].ptr<float>(y) + x0;
      for (int n = 0; n < num; n += kOrientationBlock) {
        SteeredMagnitudes(&coefficients[static_cast<size_t>(n) * num_basis], rows.data(), num_basis,
                          span, &magnitudes[static_cast<size_t>(n) * span]);
      }
      std::fill(best, best + span, -1.0f);
      std::fill(index, index + span, 0);
      for (int n = 0; n < num; ++n) {
        UpdateArgmax(n, &magnitudes[static_cast<size_t>(n) * span], span, best, index);
      }
      for (int x = 0; x < span; ++x) {
        const int n = index[x];
        left[x] = magnitudes[static_cast<size_t>((n + num - 1) % num) * span + x];
        right[x] = magnitudes[static_cast<size_t>((n + 1) % num) * span + x];
      }
    }
  };
  ParallelFor(0, h, options_.num_threads, Split::kInterleaved, steer_rows);
  return result;
}

}  // namespace hair4d
