#include "core/orientation/filter_bank.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <string>

#include "core/util/error.h"

namespace hair4d {
namespace {

constexpr double kMaxFilterDifference = 1e-4;  // FFT vs direct, absolute, unit-norm kernels
constexpr double kMaxKernelMean = 1e-6;
constexpr int kMaxDefaultBasisKernels = 40;         // vs 180 kernels
constexpr double kMaxSteeredMagnitudeError = 1e-2;  // relative to the exact maximum
// Image in [0, 1], unit-norm kernels: |response| up to about 5; the basis keeps
// 1 - 1e-5 of the kernel energy.
constexpr double kMaxSteeredAbsoluteError = 5e-3;
constexpr double kMinSteeredArgmaxShare = 0.99;  // pixels whose steered argmax is near-optimal

cv::Mat RandomImage(int width, int height, uint64_t seed) {
  cv::Mat image(height, width, CV_32F);
  cv::RNG rng(seed);
  rng.fill(image, cv::RNG::UNIFORM, 0.0, 1.0);
  return image;
}

class FilterBankKernelTest : public ::testing::TestWithParam<FilterKernel> {};

TEST_P(FilterBankKernelTest, FftFilteringEqualsDirectFilter2D) {
  FilterBankOptions options;
  options.kernel = GetParam();
  options.num_orientations = 12;
  const FilterBank bank(options);
  const cv::Mat image = RandomImage(37, 29, 7);
  for (int n = 0; n < bank.num_orientations(); ++n) {
    cv::Mat direct;
    cv::filter2D(image, direct, CV_32F, bank.Kernel(n), cv::Point(-1, -1), 0,
                 cv::BORDER_REFLECT_101);
    const cv::Mat fft = bank.Apply(image, n);
    ASSERT_EQ(fft.size(), image.size());
    EXPECT_LT(cv::norm(fft, direct, cv::NORM_INF), kMaxFilterDifference) << "n = " << n;
  }
}

TEST_P(FilterBankKernelTest, KernelsAreZeroMeanUnitNormAndEven) {
  FilterBankOptions options;
  options.kernel = GetParam();
  const FilterBank bank(options);
  for (int n = 0; n < bank.num_orientations(); n += 17) {
    const cv::Mat& k = bank.Kernel(n);
    ASSERT_EQ(k.rows, options.kernel_size_px);
    ASSERT_EQ(k.cols, options.kernel_size_px);
    EXPECT_NEAR(cv::sum(k)[0], 0.0, kMaxKernelMean);
    EXPECT_NEAR(cv::norm(k, cv::NORM_L2), 1.0, 1e-5);
    cv::Mat flipped;
    cv::flip(k, flipped, -1);
    EXPECT_LT(cv::norm(k, flipped, cv::NORM_INF), 1e-6);
  }
}

TEST_P(FilterBankKernelTest, MaxResponseMatchesExhaustiveSearch) {
  for (int threads : {1, 2, 3}) {
    FilterBankOptions options;
    options.kernel = GetParam();
    options.num_orientations = 16;
    options.steering_tolerance = 0;  // every harmonic: the steered bank is the exact bank
    options.num_threads = threads;
    const FilterBank bank(options);
    const cv::Mat image = RandomImage(23, 19, 11);
    std::vector<cv::Mat> magnitudes;
    for (int n = 0; n < bank.num_orientations(); ++n)
      magnitudes.push_back(cv::abs(bank.Apply(image, n)));
    const BankMaxResponse max = bank.MaxResponse(image);
    const int num = bank.num_orientations();
    for (int y = 0; y < image.rows; ++y) {
      for (int x = 0; x < image.cols; ++x) {
        int best = 0;
        for (int n = 1; n < num; ++n) {
          if (magnitudes[n].at<float>(y, x) > magnitudes[best].at<float>(y, x)) best = n;
        }
        // Exact ties (mirror-symmetric borders) may go either way.
        const int chosen = max.best_index.at<int>(y, x);
        ASSERT_GE(chosen, 0);
        ASSERT_LT(chosen, num);
        ASSERT_NEAR(magnitudes[chosen].at<float>(y, x), magnitudes[best].at<float>(y, x), 1e-6)
            << "threads " << threads;
        EXPECT_NEAR(max.best.at<float>(y, x), magnitudes[best].at<float>(y, x), 1e-6);
        EXPECT_NEAR(max.left.at<float>(y, x), magnitudes[(chosen + num - 1) % num].at<float>(y, x),
                    1e-6);
        EXPECT_NEAR(max.right.at<float>(y, x), magnitudes[(chosen + 1) % num].at<float>(y, x),
                    1e-6);
      }
    }
  }
}

TEST_P(FilterBankKernelTest, DefaultSteerableBasisIsSmallAndMatchesTheExactBank) {
  FilterBankOptions options;
  options.kernel = GetParam();
  const FilterBank bank(options);
  EXPECT_LE(bank.steering_residual(), options.steering_tolerance);
  EXPECT_LT(bank.num_basis_kernels(), kMaxDefaultBasisKernels);
  const cv::Mat image = RandomImage(41, 33, 13);
  const BankMaxResponse steered = bank.MaxResponse(image);
  std::vector<cv::Mat> magnitudes;
  for (int n = 0; n < bank.num_orientations(); ++n) {
    magnitudes.push_back(cv::abs(bank.Apply(image, n)));
  }
  // The steered argmax is (nearly) the exact argmax of the 180 exact kernels.
  int near_optimal = 0;
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      float best = 0;
      for (const cv::Mat& m : magnitudes) best = std::max(best, m.at<float>(y, x));
      const float chosen = magnitudes[steered.best_index.at<int>(y, x)].at<float>(y, x);
      if (chosen >= (1 - kMaxSteeredMagnitudeError) * best) ++near_optimal;
      EXPECT_NEAR(steered.best.at<float>(y, x), best, kMaxSteeredAbsoluteError);
    }
  }
  EXPECT_GE(near_optimal, kMinSteeredArgmaxShare * image.total());
}

INSTANTIATE_TEST_SUITE_P(BothKernels, FilterBankKernelTest,
                         ::testing::Values(FilterKernel::kGabor, FilterKernel::kOrientedDoG));

TEST(FilterBank, MaskedMaxResponseSteersOnlyEachRowsStretchOfTheMask) {
  const FilterBank bank(FilterBankOptions{});
  const cv::Mat image = RandomImage(57, 40, 21);
  cv::Mat mask = cv::Mat::zeros(image.size(), CV_8U);
  cv::circle(mask, cv::Point(30, 18), 9, cv::Scalar(255), cv::FILLED);
  mask.at<uchar>(35, 3) = 1;   // a lone pixel: its row's stretch is that pixel
  mask.at<uchar>(35, 50) = 1;  // ... and now the stretch between the two
  const BankMaxResponse whole = bank.MaxResponse(image);
  const BankMaxResponse masked = bank.MaxResponse(image, mask);
  int steered = 0;
  for (int y = 0; y < image.rows; ++y) {
    int first = image.cols, last = -1;
    for (int x = 0; x < image.cols; ++x) {
      if (mask.at<uchar>(y, x)) first = std::min(first, x), last = x;
    }
    for (int x = 0; x < image.cols; ++x) {
      if (x >= first && x <= last) {
        ++steered;
        ASSERT_EQ(masked.best_index.at<int>(y, x), whole.best_index.at<int>(y, x)) << x << "," << y;
        ASSERT_EQ(masked.best.at<float>(y, x), whole.best.at<float>(y, x)) << x << "," << y;
        ASSERT_EQ(masked.left.at<float>(y, x), whole.left.at<float>(y, x)) << x << "," << y;
        ASSERT_EQ(masked.right.at<float>(y, x), whole.right.at<float>(y, x)) << x << "," << y;
      } else {
        ASSERT_EQ(masked.best.at<float>(y, x), 0.0f) << x << "," << y;
        ASSERT_EQ(masked.best_index.at<int>(y, x), 0) << x << "," << y;
      }
    }
  }
  EXPECT_EQ(steered, cv::countNonZero(mask) - 2 + 48);  // row 35: columns 3..50
  EXPECT_THROW(bank.MaxResponse(image, cv::Mat::zeros(10, 10, CV_8U)), MismatchError);
  EXPECT_THROW(bank.MaxResponse(image, cv::Mat::zeros(image.size(), CV_32F)), MismatchError);
}

TEST(FilterBank, KernelRespondsMostAcrossItsOrientation) {
  const FilterBank bank(FilterBankOptions{});
  // Gabor carrier runs across the strand: at θ = 0 the kernel varies along y.
  const cv::Mat& k = bank.Kernel(0);
  const int c = k.rows / 2;
  EXPECT_GT(k.at<float>(c, c), 0.0f);
  EXPECT_LT(k.at<float>(c + 2, c), 0.0f);  // half a wavelength across: negative lobe
  EXPECT_GT(k.at<float>(c, c + 2), 0.0f);  // along the strand: same sign
}

void ExpectOptionsError(const FilterBankOptions& options, const std::string& field,
                        const std::string& value) {
  try {
    options.Validate();
    FAIL() << "expected OptionsError for " << field;
  } catch (const OptionsError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(field), std::string::npos) << message;
    EXPECT_NE(message.find(value), std::string::npos) << message;
    EXPECT_NE(message.find("rule"), std::string::npos) << message;
  }
}

TEST(FilterBankOptions, ValidateNamesFieldValueAndRule) {
  FilterBankOptions o;
  EXPECT_NO_THROW(o.Validate());
  o = {};
  o.num_orientations = 2;
  ExpectOptionsError(o, "num_orientations", "2");
  o = {};
  o.sigma_along_px = 0;
  ExpectOptionsError(o, "sigma_along_px", "0");
  o = {};
  o.sigma_across_px = -1;
  ExpectOptionsError(o, "sigma_across_px", "-1");
  o = {};
  o.wavelength_px = 1.5;
  ExpectOptionsError(o, "wavelength_px", "1.5");
  o = {};
  o.dog_sigma_across_px = 40;
  ExpectOptionsError(o, "dog_sigma_across_px", "40");
  o = {};
  o.kernel_size_px = 16;
  ExpectOptionsError(o, "kernel_size_px", "16");
  o = {};
  o.steering_tolerance = 0.5;
  ExpectOptionsError(o, "steering_tolerance", "0.5");
  o = {};
  o.num_threads = 0;
  ExpectOptionsError(o, "num_threads", "0");
  o = {};
  o.num_orientations = 1;
  EXPECT_THROW(FilterBank bank(o), OptionsError);
}

}  // namespace
}  // namespace hair4d
