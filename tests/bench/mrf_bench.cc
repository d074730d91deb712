// Alpha-expansion (core/stereo/mrf.h) at the capture resolution, 640×480 with 96
// labels, on a synthetic noisy cost: a slanted plane with a step, a V-shaped cost
// profile around each pixel's observed label, uniform noise and 20% outliers.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "core/stereo/mrf.h"

namespace hair4d {
namespace {

constexpr int kWidth = 640;
constexpr int kHeight = 480;
constexpr int kLabels = 96;

const CostVolume& SyntheticCost() {
  static const CostVolume cost = [] {
    std::mt19937 rng(1);
    std::uniform_real_distribution<float> noise(0.0f, 0.3f);
    std::uniform_real_distribution<double> coin(0.0, 1.0);
    std::uniform_int_distribution<int> any_label(0, kLabels - 1);
    CostVolume c(kWidth, kHeight, kLabels);
    for (int y = 0; y < kHeight; ++y) {
      for (int x = 0; x < kWidth; ++x) {
        const int truth = 20 + (x * 40) / kWidth + (y > kHeight / 2 ? 25 : 0);
        const int k_obs = coin(rng) < 0.2 ? any_label(rng) : truth;
        for (int k = 0; k < kLabels; ++k) {
          c.at(k, y, x) = std::min(1.0f, std::abs(k - k_obs) / 4.0f) + noise(rng);
        }
      }
    }
    return c;
  }();
  return cost;
}

void Run(benchmark::State& state, const MrfOptions& options) {
  const CostVolume& cost = SyntheticCost();
  MrfSummary summary;
  for (auto _ : state) {
    const MrfResult result = SolveMrf(options, cost, MrfTerms());
    summary = result.summary;
    benchmark::DoNotOptimize(result.labels.data);
  }
  state.counters["sweeps"] = summary.sweeps;
  state.counters["moves"] = summary.moves_solved;
  state.counters["E_wta"] = summary.initial_energy;
  state.counters["E_final"] = summary.final_energy;
}

void BM_AlphaExpansionExact(benchmark::State& state) {
  MrfOptions options;
  options.label_skip_margin.reset();
  Run(state, options);
}

// Default options: label skipping on.
void BM_AlphaExpansionLabelSkip(benchmark::State& state) { Run(state, MrfOptions()); }

BENCHMARK(BM_AlphaExpansionExact)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK(BM_AlphaExpansionLabelSkip)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace
}  // namespace hair4d

BENCHMARK_MAIN();
