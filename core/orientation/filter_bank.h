// Oriented filter bank for hair orientation fields (ALGORITHM.md §1; Luo et al.,
// "Multi-View Hair Capture using Orientation Fields", CVPR 2012).
//
// Conventions: images are single-channel CV_32F grey in [0, 1]; pixel (0,0) is
// the centre of the top-left pixel; u = x (right), v = y (down). Orientation
// θ_n = n·π/N, n = 0..N-1, is the strand direction measured from the image x
// axis toward +y. Kernel n responds most to a strand running along θ_n:
//   u' =  u cosθ + v sinθ   (along the strand)
//   v' = -u sinθ + v cosθ   (across the strand)
// Kernels are even (point-symmetric), zero-mean (the mean is removed under the
// Gaussian envelope) and scaled to unit L2 norm, so every orientation and both
// kernel shapes give comparable |response|.
//
// Filtering is correlation with border reflect-101, exactly what cv::filter2D
// computes, done in the Fourier domain. MaxResponse does not filter with all N
// kernels: the sampled bank K_n is steerable through its angular Fourier
// series (Freeman & Adelson 1991, "The design and use of steerable filters"),
//   A_m = (1/N) Σ_n K_n e^{-i m 2θ_n},   K_n = Σ_{|m|≤M} A_m e^{i m 2θ_n},
// so the image is filtered with the 2M+1 real basis kernels (Re A_m, Im A_m)
// only (the image spectrum once, one spectrum product and one inverse DFT per
// basis kernel), and the N responses are their per-pixel linear combinations.
// M is the smallest order whose left-out kernel energy is at most
// steering_tolerance (the 17×17 Gabor needs M ≈ 10: 21 basis kernels instead
// of 180). Basis spectra are cached per image size inside the bank; a bank is
// safe to share between threads.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <utility>
#include <vector>

namespace hair4d {

enum class FilterKernel {
  // exp(-(u'²/2σ_u² + v'²/2σ_v²)) · cos(2π v'/λ): carrier across the strand.
  kGabor,
  // exp(-(u'²/2σ_u² + v'²/2σ_d²)) · (1 - v'²/σ_d²): negated second derivative of a
  // Gaussian across the strand, elongated along it (the review's oriented DoG).
  kOrientedDoG,
};

struct FilterBankOptions {
  int num_orientations = 180;                  // N, orientations θ_n = nπ/N; [4, 1024]
  FilterKernel kernel = FilterKernel::kGabor;  // kernel shape
  double sigma_along_px = 2.4;                 // σ_u, envelope along the strand, pixels; (0, 32]
  double sigma_across_px = 1.8;      // σ_v, Gabor envelope across the strand, pixels; (0, 32]
  double wavelength_px = 4.0;        // λ, Gabor carrier wavelength, pixels; [2, 64]
  double dog_sigma_across_px = 1.0;  // σ_d, oriented-DoG width across the strand, pixels; (0, 32]
  int kernel_size_px = 17;           // kernel side, pixels; odd, [3, 65]
  double steering_tolerance = 1e-5;  // kernel energy share left out of the steerable
                                     // basis; [0, 0.01], 0 keeps every harmonic (exact)
  int num_threads = 2;               // worker threads (basis filters, then rows); [1, 64]

  // Throws OptionsError naming the field, its value and the rule.
  void Validate() const;
};

// Per-pixel maximum of |response| over the bank, with the neighbouring
// orientations' magnitudes (wrapping: n*-1 of 0 is N-1) for sub-bin refinement.
struct BankMaxResponse {
  cv::Mat best_index;  // CV_32S, n* = argmax_n |K_n * I|, ties to the lowest n
  cv::Mat best;        // CV_32F, |K_n* * I|
  cv::Mat left;        // CV_32F, |K_(n*-1 mod N) * I|
  cv::Mat right;       // CV_32F, |K_(n*+1 mod N) * I|
};

class FilterBank {
 public:
  // Validates `options` (throws OptionsError) and builds the kernels.
  explicit FilterBank(const FilterBankOptions& options);

  const FilterBankOptions& options() const { return options_; }
  int num_orientations() const { return options_.num_orientations; }
  // θ_n = n·π/N, radians.
  double Orientation(int n) const;
  // Kernel n, CV_32F, kernel_size_px × kernel_size_px, centre at (r, r).
  const cv::Mat& Kernel(int n) const { return kernels_[n]; }
  // Highest angular harmonic M kept in the steerable basis, and the basis size 2M+1
  // (2M when M = N/2, whose sine part vanishes).
  int steering_order() const { return steering_order_; }
  int num_basis_kernels() const { return static_cast<int>(basis_.size()); }
  // Share of the bank's energy the steerable basis leaves out, Σ_n |K_n - K̂_n|² / Σ_n |K_n|².
  double steering_residual() const { return steering_residual_; }

  // Response of the exact kernel n on `image` (CV_32FC1): correlation,
  // reflect-101 border, same size as the image. Computed through the DFT.
  cv::Mat Apply(const cv::Mat& image, int n) const;

  // argmax over all N orientations of |steered response| per pixel, threaded
  // over basis kernels and then rows; no per-pixel allocation. `image` is CV_32FC1.
  // With a `mask` (CV_8U of the image's size, non-zero = wanted) only the stretch of
  // each row from its first to its last wanted pixel is steered, the rest of the
  // outputs being 0: the steering is most of the work, and hair covers a small part
  // of a frame. Throws MismatchError on a mask of another size or type.
  BankMaxResponse MaxResponse(const cv::Mat& image, const cv::Mat& mask = cv::Mat()) const;

 private:
  struct Spectra {
    int dft_width = 0;
    int dft_height = 0;
    std::vector<cv::Mat> kernels;  // CCS-packed spectra of the padded basis kernels
  };
  // CCS spectrum of `kernel` placed for correlation on a dft_height × dft_width torus.
  cv::Mat KernelSpectrum(const cv::Mat& kernel, int dft_width, int dft_height) const;
  // Spectra for the DFT size of an image of this size (built on first use).
  std::shared_ptr<const Spectra> SpectraFor(int width, int height) const;
  // Image padded by reflect-101 and wrapped so that the circular correlation's
  // rows/columns [0, H) × [0, W) are the filter2D result, then its spectrum.
  cv::Mat ImageSpectrum(const cv::Mat& image, const Spectra& spectra) const;

  FilterBankOptions options_;
  std::vector<cv::Mat> kernels_;
  std::vector<cv::Mat> basis_;                // steerable basis kernels, CV_32F
  std::vector<float> steering_coefficients_;  // [n * basis + b]: K̂_n = Σ_b c_nb basis_b
  int steering_order_ = 0;
  double steering_residual_ = 0.0;
  mutable std::mutex cache_mutex_;
  mutable std::map<std::pair<int, int>, std::shared_ptr<const Spectra>> cache_;
};

// Kernel of orientation θ (radians) for these options, CV_32F, zero-mean, unit
// L2 norm. FilterBank uses it for θ_n; exposed for tests and previews.
cv::Mat MakeOrientedKernel(const FilterBankOptions& options, double theta_rad);

}  // namespace hair4d
