#include "core/orientation/filter_bank.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>
#include <thread>

#include "core/util/error.h"

namespace hair4d {
namespace {

void Require(bool ok, const std::string& field, double value, const std::string& rule) {
  if (ok) return;
  std::ostringstream value_text;
  value_text << value;
  throw OptionsError("FilterBankOptions." + field,
                     "value " + value_text.str() + " violates rule: " + rule);
}

// Runs fn(t) for t = 0..num_threads-1, on threads when num_threads > 1.
template <typename Fn>
void RunThreads(int num_threads, Fn fn) {
  if (num_threads <= 1) {
    fn(0);
    return;
  }
  std::vector<std::thread> threads;
  threads.reserve(num_threads);
  for (int t = 0; t < num_threads; ++t) threads.emplace_back(fn, t);
  for (auto& thread : threads) thread.join();
}

// Per-thread state of the streaming argmax over a contiguous orientation range.
struct ArgmaxState {
  cv::Mat best, left, right, prev;  // CV_32F, image size
  cv::Mat best_index;               // CV_32S
};

}  // namespace

void FilterBankOptions::Validate() const {
  Require(num_orientations >= 4 && num_orientations <= 1024, "num_orientations",
          num_orientations, "must be in [4, 1024]");
  Require(sigma_along_px > 0 && sigma_along_px <= 32, "sigma_along_px", sigma_along_px,
          "must be in (0, 32]");
  Require(sigma_across_px > 0 && sigma_across_px <= 32, "sigma_across_px", sigma_across_px,
          "must be in (0, 32]");
  Require(wavelength_px >= 2 && wavelength_px <= 64, "wavelength_px", wavelength_px,
          "must be in [2, 64]");
  Require(dog_sigma_across_px > 0 && dog_sigma_across_px <= 32, "dog_sigma_across_px",
          dog_sigma_across_px, "must be in (0, 32]");
  Require(kernel_size_px >= 3 && kernel_size_px <= 65 && kernel_size_px % 2 == 1,
          "kernel_size_px", kernel_size_px, "must be odd and in [3, 65]");
  Require(num_threads >= 1 && num_threads <= 64, "num_threads", num_threads,
          "must be in [1, 64]");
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
      envelope.at<double>(i, j) = std::exp(-(along * along / (2 * sigma_u * sigma_u) +
                                             across * across / (2 * sigma_v * sigma_v)));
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
  kernels_.reserve(options_.num_orientations);
  for (int n = 0; n < options_.num_orientations; ++n) {
    kernels_.push_back(MakeOrientedKernel(options_, Orientation(n)));
  }
}

double FilterBank::Orientation(int n) const { return n * M_PI / options_.num_orientations; }

std::shared_ptr<const FilterBank::Spectra> FilterBank::SpectraFor(int width, int height) const {
  std::lock_guard<std::mutex> lock(cache_mutex_);
  auto it = cache_.find({width, height});
  if (it != cache_.end()) return it->second;

  const int r = options_.kernel_size_px / 2;
  auto spectra = std::make_shared<Spectra>();
  spectra->dft_width = cv::getOptimalDFTSize(width + 2 * r);
  spectra->dft_height = cv::getOptimalDFTSize(height + 2 * r);
  const int num = options_.num_orientations;
  spectra->kernels.resize(num);
  const int num_threads = std::min(options_.num_threads, num);
  RunThreads(num_threads, [&](int t) {
    cv::Mat padded(spectra->dft_height, spectra->dft_width, CV_32F);
    for (int n = t; n < num; n += num_threads) {
      padded.setTo(0);
      // h(t) = K(-t) on the torus, so circular convolution is correlation.
      const cv::Mat& kernel = kernels_[n];
      for (int i = -r; i <= r; ++i) {
        const int row = (-i + spectra->dft_height) % spectra->dft_height;
        for (int j = -r; j <= r; ++j) {
          const int col = (-j + spectra->dft_width) % spectra->dft_width;
          padded.at<float>(row, col) = kernel.at<float>(i + r, j + r);
        }
      }
      cv::dft(padded, spectra->kernels[n], 0);
    }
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
    std::copy(src + r, src + w + 2 * r, dst);                // x in [0, W + r)
    std::copy(src, src + r, dst + spectra.dft_width - r);    // x in [-r, 0)
  }
  cv::Mat spectrum;
  cv::dft(padded, spectrum, 0);
  return spectrum;
}

cv::Mat FilterBank::Apply(const cv::Mat& image, int n) const {
  assert(n >= 0 && n < num_orientations());
  const auto spectra = SpectraFor(image.cols, image.rows);
  const cv::Mat spectrum = ImageSpectrum(image, *spectra);
  cv::Mat product, response;
  cv::mulSpectrums(spectrum, spectra->kernels[n], product, 0);
  cv::dft(product, response, cv::DFT_INVERSE | cv::DFT_SCALE | cv::DFT_REAL_OUTPUT, image.rows);
  return response(cv::Rect(0, 0, image.cols, image.rows)).clone();
}

BankMaxResponse FilterBank::MaxResponse(const cv::Mat& image) const {
  assert(image.type() == CV_32FC1);
  const int w = image.cols, h = image.rows;
  const int num = num_orientations();
  const auto spectra = SpectraFor(w, h);
  const cv::Mat spectrum = ImageSpectrum(image, *spectra);

  const int num_threads = std::min(options_.num_threads, num);
  std::vector<ArgmaxState> states(num_threads);
  RunThreads(num_threads, [&](int t) {
    // Candidates [begin, end); slices begin-1 and end are computed for the
    // neighbours of the chunk's ends (wrapping).
    const int begin = static_cast<int>(static_cast<long>(num) * t / num_threads);
    const int end = static_cast<int>(static_cast<long>(num) * (t + 1) / num_threads);
    ArgmaxState& state = states[t];
    state.best = cv::Mat(h, w, CV_32F, cv::Scalar(-1.0f));
    state.left = cv::Mat::zeros(h, w, CV_32F);
    state.right = cv::Mat::zeros(h, w, CV_32F);
    state.prev = cv::Mat(h, w, CV_32F);
    state.best_index = cv::Mat(h, w, CV_32S, cv::Scalar(-1));
    cv::Mat product(spectra->dft_height, spectra->dft_width, CV_32F);
    cv::Mat response(spectra->dft_height, spectra->dft_width, CV_32F);
    for (int step = begin - 1; step <= end; ++step) {
      const int n = (step + num) % num;
      cv::mulSpectrums(spectrum, spectra->kernels[n], product, 0);
      cv::dft(product, response, cv::DFT_INVERSE | cv::DFT_SCALE | cv::DFT_REAL_OUTPUT, h);
      const bool candidate = step >= begin && step < end;
      for (int y = 0; y < h; ++y) {
        const float* res = response.ptr<float>(y);
        float* prev = state.prev.ptr<float>(y);
        float* best = state.best.ptr<float>(y);
        float* left = state.left.ptr<float>(y);
        float* right = state.right.ptr<float>(y);
        int* index = state.best_index.ptr<int>(y);
        for (int x = 0; x < w; ++x) {
          const float mag = std::fabs(res[x]);
          if (index[x] == step - 1 && step - 1 >= begin) right[x] = mag;
          if (candidate && mag > best[x]) {
            best[x] = mag;
            index[x] = step;
            left[x] = prev[x];
          }
          prev[x] = mag;
        }
      }
    }
  });

  BankMaxResponse result;
  result.best = states[0].best;
  result.left = states[0].left;
  result.right = states[0].right;
  result.best_index = states[0].best_index;
  for (int t = 1; t < num_threads; ++t) {
    for (int y = 0; y < h; ++y) {
      float* best = result.best.ptr<float>(y);
      float* left = result.left.ptr<float>(y);
      float* right = result.right.ptr<float>(y);
      int* index = result.best_index.ptr<int>(y);
      const float* t_best = states[t].best.ptr<float>(y);
      const float* t_left = states[t].left.ptr<float>(y);
      const float* t_right = states[t].right.ptr<float>(y);
      const int* t_index = states[t].best_index.ptr<int>(y);
      for (int x = 0; x < w; ++x) {
        if (t_best[x] > best[x]) {
          best[x] = t_best[x];
          left[x] = t_left[x];
          right[x] = t_right[x];
          index[x] = t_index[x];
        }
      }
    }
  }
  return result;
}

}  // namespace hair4d
