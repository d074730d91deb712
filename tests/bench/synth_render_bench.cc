// Speed of the synthetic renderer: one frame of the 4-camera front rig at
// 640x480 with 10,000 strands (simulation, view-independent shading and the
// four views). Run: build-*/tests/bench/synth_render_bench
#include <benchmark/benchmark.h>

#include "data/synth/renderer.h"

namespace hair4d::synth {
namespace {

void BM_RenderFrameFourViews(benchmark::State& state) {
  HairOptions hair;
  hair.strand_count = static_cast<int>(state.range(0));
  const HairModel model = GenerateHair(hair);
  const Rig rig = MakeRig(RigPreset::kFront, 640, 480);
  const RenderOptions options;
  StrandSimulator sim(model, HeadMotionOptions(), DynamicsOptions(), rig.frame_rate_hz);
  int frame = 0;
  for (auto _ : state) {
    const PreparedFrame prepared = PrepareFrame(model, sim.Frame(frame++), options);
    std::vector<RenderedView> views = RenderHairViews(rig, model, {&prepared}, options, 1, frame);
    benchmark::DoNotOptimize(views.data());
  }
  state.counters["views"] = 4;
}
BENCHMARK(BM_RenderFrameFourViews)->Arg(10000)->Unit(benchmark::kMillisecond)->Iterations(5);

void BM_PrepareFrame(benchmark::State& state) {
  HairOptions hair;
  hair.strand_count = 10000;
  const HairModel model = GenerateHair(hair);
  StrandSimulator sim(model, HeadMotionOptions(), DynamicsOptions(), 100.0);
  const HairFrame frame = sim.Frame(0);
  for (auto _ : state) benchmark::DoNotOptimize(PrepareFrame(model, frame, RenderOptions()));
}
BENCHMARK(BM_PrepareFrame)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
}  // namespace hair4d::synth

BENCHMARK_MAIN();
