// Data term and aggregation of one reference view at 640×480 with ~100 depth
// labels (ALGORITHM.md §3-§4): orientation cost volume against 3 adjacent views
// (3 pyramid levels), guided-filter aggregation, and the NCC baseline, on a
// strand-textured plane seen by a 4-camera rig. Inputs (orientation pyramids)
// are computed once outside the timed loop.
#include <benchmark/benchmark.h>

#include <vector>

#include "core/orientation/filter_bank.h"
#include "core/orientation/orientation_field.h"
#include "core/stereo/aggregation.h"
#include "core/stereo/label_range.h"
#include "core/stereo/ncc_cost.h"
#include "core/stereo/orientation_cost.h"
#include "tests/core/stereo/plane_scene.h"

namespace hair4d {
namespace {

constexpr int kWidth = 640;
constexpr int kHeight = 480;
constexpr double kFocal_px = 800;
constexpr double kDepth_m = 0.6;

struct Frame {
  std::vector<Camera> cameras;
  std::vector<cv::Mat> images;
  std::vector<OrientationPyramid> pyramids;
  DepthLabels labels;
};

const Frame& TheFrame() {
  static const Frame frame = [] {
    Frame f;
    f.cameras = testing::PlaneRig(kWidth, kHeight, kFocal_px, kDepth_m, 0.12);
    const cv::Mat texture = testing::StrandTexture(3);
    const FilterBank bank(FilterBankOptions{});
    for (const Camera& camera : f.cameras) {
      f.images.push_back(testing::RenderPlane(camera, texture, kDepth_m));
      f.pyramids.push_back(
          ComputeOrientationPyramid(f.images.back(), cv::Mat(), bank, OrientationFieldOptions{}));
    }
    // [0.45, 0.8] m with these baselines: 96 labels (f·b·Δ(1/z) + 1).
    LabelRangeOptions options;
    f.labels = LabelsForRange(f.cameras, 0, DepthRange{0.45, 0.8}, options);
    return f;
  }();
  return frame;
}

void BM_OrientationCostVolume(benchmark::State& state) {
  const Frame& f = TheFrame();
  OrientationCostOptions options;
  options.num_threads = static_cast<int>(state.range(0));
  for (auto _ : state) {
    benchmark::DoNotOptimize(ComputeOrientationCost(f.cameras, f.pyramids, 0, f.labels, options));
  }
  state.counters["labels"] = f.labels.count;
}
BENCHMARK(BM_OrientationCostVolume)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_GuidedAggregation(benchmark::State& state) {
  const Frame& f = TheFrame();
  const MatchingCost cost = ComputeOrientationCost(f.cameras, f.pyramids, 0, f.labels, {});
  AggregationOptions options;
  options.num_threads = static_cast<int>(state.range(0));
  for (auto _ : state) {
    state.PauseTiming();
    CostVolume volume = cost.volume;
    state.ResumeTiming();
    AggregateCost(f.pyramids[0].levels[0].re, f.pyramids[0].levels[0].im, cost.valid, options,
                  &volume);
    benchmark::DoNotOptimize(volume.data());
  }
  state.counters["labels"] = f.labels.count;
}
BENCHMARK(BM_GuidedAggregation)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_OrientationCostPlusGuidedAggregation(benchmark::State& state) {
  const Frame& f = TheFrame();
  for (auto _ : state) {
    MatchingCost cost = ComputeOrientationCost(f.cameras, f.pyramids, 0, f.labels, {});
    AggregateCost(f.pyramids[0].levels[0].re, f.pyramids[0].levels[0].im, cost.valid, {},
                  &cost.volume);
    benchmark::DoNotOptimize(cost.volume.data());
  }
  state.counters["labels"] = f.labels.count;
}
BENCHMARK(BM_OrientationCostPlusGuidedAggregation)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_NccCostVolume(benchmark::State& state) {
  const Frame& f = TheFrame();
  for (auto _ : state) {
    benchmark::DoNotOptimize(ComputeNccCost(f.cameras, f.images, {}, 0, f.labels, {}));
  }
  state.counters["labels"] = f.labels.count;
}
BENCHMARK(BM_NccCostVolume)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace hair4d

BENCHMARK_MAIN();
