// Issue 18: the fused oriented points of an --all-references run under other consistency
// thresholds, without running the stereo again (docs/notes/2026-12-19-strand-stereo-evidence.md).
//
//   fusion_harness CAPTURE RUN_OUT NEW_OUT FRAMES max_px max_rel max_angle_deg min_views
//
// Reads RUN_OUT's depth/ and direction/ of every camera for frames "A:B", fuses them with
// the thresholds given and writes NEW_OUT/points/ (and links NEW_OUT/depth, direction to
// RUN_OUT's), so that `hair4d eval --out NEW_OUT` scores the new cloud.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>

#include "core/io/rig_json.h"
#include "core/stereo/line_fusion.h"
#include "pipeline/frame_range.h"
#include "pipeline/output_folder.h"
#include "tests/bench/harness_main.h"

namespace hair4d {
namespace {

int Main(int argc, char** argv) {
  if (argc != 9) {
    std::cerr << "usage: fusion_harness CAPTURE RUN_OUT NEW_OUT FRAMES max_px max_rel "
                 "max_angle_deg min_views\n";
    return 2;
  }
  namespace fs = std::filesystem;
  const Rig rig = ReadRigJson(fs::path(argv[1]) / "rig.json");
  const OutputFolder run(argv[2], rig), fused(argv[3], rig);
  fs::create_directories(argv[3]);
  for (const char* folder : {"depth", "direction"}) {
    const fs::path link = fs::path(argv[3]) / folder;
    if (!fs::exists(link))
      fs::create_directory_symlink(fs::absolute(fs::path(argv[2]) / folder), link);
  }
  LineConsistencyOptions options;
  options.max_reprojection_px = std::stod(argv[5]);
  options.max_relative_depth = std::stod(argv[6]);
  options.max_angle_deg = std::stod(argv[7]);
  options.min_agreeing_views = std::stoi(argv[8]);
  const FrameRange range = ParseFrameRange(argv[4], 1 << 20);
  std::vector<int> cameras, frames;
  for (size_t c = 0; c < rig.cameras.size(); ++c) cameras.push_back(static_cast<int>(c));
  for (int f = range.first; f < range.last; ++f) {
    const std::vector<DepthMap> depths = run.ReadDepthMaps(cameras, f);
    std::vector<LineMap> maps;
    for (int c : cameras) {
      maps.push_back({rig.cameras[c], depths[c].depth_m, run.ReadDirection(c, f),
                      cv::Mat::ones(depths[c].depth_m.size(), CV_32F)});
    }
    LineFusionSummary summary;
    fused.WritePoints(f, FuseLineMaps(options, maps, &summary));
    frames.push_back(f);
    std::printf("frame %d: %d points\n", f, summary.points);
  }
  fused.WritePointsPvd(frames);
  return 0;
}

}  // namespace
}  // namespace hair4d

int main(int argc, char** argv) { return hair4d::RunHarness(hair4d::Main, argc, argv); }
