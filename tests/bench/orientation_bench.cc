// Orientation fields of one frame: 4 views × 3 pyramid levels at 640×480 with
// the default 180-orientation Gabor bank (ALGORITHM.md §1), and one view's
// single level, and the field averaging, on strand-like synthetic images. The kernel spectra are
// cached in the bank by the first iteration (reported separately as BankSetup).
#include <benchmark/benchmark.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "core/orientation/filter_bank.h"
#include "core/orientation/orientation_field.h"

namespace hair4d {
namespace {

constexpr int kWidth = 640;
constexpr int kHeight = 480;
constexpr int kNumViews = 4;

// Random smooth strands (bright curves on a dark background), fixed seed.
cv::Mat StrandImage(uint64_t seed) {
  cv::Mat image(kHeight, kWidth, CV_8U, cv::Scalar(40));
  cv::RNG rng(seed);
  for (int i = 0; i < 1500; ++i) {
    double x = rng.uniform(0, kWidth), y = rng.uniform(0, kHeight);
    double angle = rng.uniform(0.0, M_PI);
    for (int s = 0; s < 20; ++s) {
      const double nx = x + 4 * std::cos(angle), ny = y + 4 * std::sin(angle);
      cv::line(image, cv::Point(cvRound(x), cvRound(y)), cv::Point(cvRound(nx), cvRound(ny)),
               cv::Scalar(rng.uniform(120, 255)), 1, cv::LINE_AA);
      x = nx;
      y = ny;
      angle += rng.gaussian(0.08);
    }
  }
  return image;
}

cv::Mat EllipseMask() {
  cv::Mat mask = cv::Mat::zeros(kHeight, kWidth, CV_8U);
  cv::ellipse(mask, cv::Point(kWidth / 2, kHeight / 2), cv::Size(260, 200), 0, 0, 360,
              cv::Scalar(255), cv::FILLED);
  return mask;
}

void BM_OrientationFrame4Views3Levels(benchmark::State& state) {
  FilterBankOptions bank_options;
  bank_options.num_threads = static_cast<int>(state.range(0));
  const FilterBank bank(bank_options);
  std::vector<cv::Mat> images;
  for (int v = 0; v < kNumViews; ++v) images.push_back(StrandImage(100 + v));
  const cv::Mat mask = EllipseMask();
  OrientationFieldOptions options;
  options.num_levels = 3;
  ComputeOrientationPyramid(images[0], mask, bank, options);  // fills the spectrum cache
  for (auto _ : state) {
    for (const cv::Mat& image : images) {
      benchmark::DoNotOptimize(ComputeOrientationPyramid(image, mask, bank, options));
    }
  }
}
BENCHMARK(BM_OrientationFrame4Views3Levels)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_OrientationSingleLevel(benchmark::State& state) {
  FilterBankOptions bank_options;
  bank_options.num_orientations = static_cast<int>(state.range(0));
  const FilterBank bank(bank_options);
  const cv::Mat image = StrandImage(7);
  const cv::Mat mask = EllipseMask();
  const OrientationFieldOptions options;
  ComputeOrientationField(image, mask, bank, options);
  for (auto _ : state)
    benchmark::DoNotOptimize(ComputeOrientationField(image, mask, bank, options));
}
BENCHMARK(BM_OrientationSingleLevel)
    ->Arg(180)
    ->Arg(90)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// SmoothOrientationField on one 640×480 level, σ = state.range(0) / 10 px (the per-frame
// pipeline averages every level of every view with σ 0.5; --save-orientation writes σ 3).
void BM_SmoothOrientationField(benchmark::State& state) {
  const FilterBank bank(FilterBankOptions{});
  const OrientationField field =
      ComputeOrientationField(StrandImage(11), EllipseMask(), bank, OrientationFieldOptions{});
  const double sigma = state.range(0) / 10.0;
  for (auto _ : state) benchmark::DoNotOptimize(SmoothOrientationField(field, sigma));
}
BENCHMARK(BM_SmoothOrientationField)->Arg(5)->Arg(30)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_BankSetup(benchmark::State& state) {
  const cv::Mat image = StrandImage(9);
  for (auto _ : state) {
    const FilterBank bank(FilterBankOptions{});
    benchmark::DoNotOptimize(bank.MaxResponse(GreyImage(image)));
  }
}
BENCHMARK(BM_BankSetup)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);

}  // namespace
}  // namespace hair4d

BENCHMARK_MAIN();
