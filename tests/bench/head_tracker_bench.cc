// Speed of the head stage (temporal/head_tracker.h) per frame, on the bench captures' scenes
// rendered in memory: 640x480, four cameras, 10,000 strands (front rig: wavy, the demo preset;
// back rig: curly), the synth's slow head motion, 2 threads, the default head options. The
// appearance samples come from cam0's true hair depth at frame 0 (as from a run's depth
// maps), or, with /1, from the same surface as points and no depth after it (a take's head
// pass from a template, `hair4d head --template`). Counter s_per_frame: seconds per tracked
// frame after the first. Run: build/tests/bench/head_tracker_bench
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <map>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "data/synth/capture_writer.h"
#include "data/synth/renderer.h"
#include "temporal/head_tracker.h"

namespace hair4d {
namespace {

constexpr int kFrames = 8;

struct Scene {
  std::vector<Camera> cameras;
  std::vector<std::vector<cv::Mat>> grey, masks;
  std::vector<DepthMap> depth0;          // cam0's hair depth at frame 0
  std::vector<Eigen::Vector3d> points0;  // the same, as points
};

const Scene& SceneOf(synth::RigPreset rig_preset, const std::string& hair_preset) {
  static std::map<std::string, Scene> scenes;
  const std::string key = synth::RigPresetName(rig_preset) + hair_preset;
  if (scenes.count(key) != 0) return scenes[key];
  Scene& s = scenes[key];
  const synth::SynthCaptureOptions o = synth::SynthPresetOptions(hair_preset);
  const synth::HairModel model = synth::GenerateHair(o.hair);
  const Rig rig = synth::MakeRig(rig_preset, 640, 480);
  s.cameras = rig.cameras;
  synth::StrandSimulator sim(model, o.motion, o.dynamics, rig.frame_rate_hz);
  for (int f = 0; f < kFrames; ++f) {
    const synth::PreparedFrame prepared = synth::PrepareFrame(model, sim.Frame(f), o.render);
    const std::vector<synth::RenderedView> views =
        synth::RenderHairViews(rig, model, {&prepared}, o.render, 1, f);
    std::vector<cv::Mat> grey, masks;
    for (const synth::RenderedView& v : views) {
      cv::Mat g;
      cv::cvtColor(v.color, g, cv::COLOR_BGR2GRAY);
      grey.push_back(g);
      masks.push_back(v.mask);
    }
    s.grey.push_back(grey);
    s.masks.push_back(masks);
    if (f == 0) {
      DepthMap depth;
      depth.camera = rig.cameras[0];
      depth.depth_m = cv::Mat(views[0].depth_m.size(), CV_32F, cv::Scalar(NAN));
      views[0].depth_m.copyTo(depth.depth_m, views[0].mask);
      s.depth0.push_back(depth);
      for (int y = 0; y < depth.height(); ++y) {
        for (int x = 0; x < depth.width(); ++x) {
          const float d = depth.depth_m.at<float>(y, x);
          if (!std::isnan(d)) s.points0.push_back(depth.camera.BackProject({x, y}, d));
        }
      }
    }
  }
  return s;
}

void TrackFrames(benchmark::State& state, synth::RigPreset rig, const std::string& hair) {
  const Scene& scene = SceneOf(rig, hair);
  const bool points_only = state.range(0) == 1;
  HeadTrackerOptions options;
  options.num_threads = 2;
  double seconds = 0;
  int frames = 0;
  for (auto _ : state) {
    HeadTracker tracker(options, scene.cameras);
    for (int f = 0; f < kFrames; ++f) {
      HeadFrame frame;
      frame.frame = f;
      frame.grey = scene.grey[f];
      frame.masks = scene.masks[f];
      if (f == 0 && points_only) frame.points = &scene.points0;
      if (!points_only) frame.depths = f == 0 ? &scene.depth0 : nullptr;
      const auto start = std::chrono::steady_clock::now();
      const HeadStep step = tracker.Track(frame);
      const std::chrono::duration<double> took = std::chrono::steady_clock::now() - start;
      if (!step.pose) state.SkipWithError("no head pose");
      if (f > 0) {
        seconds += took.count();
        ++frames;
      }
    }
  }
  state.counters["s_per_frame"] = seconds / frames;
}

void BM_HeadTrackerFront(benchmark::State& state) {
  TrackFrames(state, synth::RigPreset::kFront, "demo");
}
void BM_HeadTrackerBack(benchmark::State& state) {
  TrackFrames(state, synth::RigPreset::kBack, "curly");
}
BENCHMARK(BM_HeadTrackerFront)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_HeadTrackerBack)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
}  // namespace hair4d

BENCHMARK_MAIN();
