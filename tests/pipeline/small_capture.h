// A small synthetic capture for the pipeline tests: 4 cameras at 160x120, 1,500 strands,
// masks and ground truth, written once per test binary into a temporary folder.
#pragma once

#include <filesystem>

#include "data/synth/capture_writer.h"
#include "tests/support/temp_dir.h"

namespace hair4d::testing {

constexpr int kSmallCaptureFrames = 4;

// The folder of the capture (rendered on first use, removed when the binary exits).
inline const std::filesystem::path& SmallCapture() {
  static TempDir dir;  // removed at exit: the binary's tests share the capture
  static const std::filesystem::path path = [] {
    synth::SynthCaptureOptions options = synth::SynthPresetOptions("demo");
    options.out_dir = dir.path() / "capture";
    options.frames = kSmallCaptureFrames;
    options.width = 160;
    options.height = 120;
    options.hair.strand_count = 1500;
    synth::WriteSynthCapture(options);
    return options.out_dir;
  }();
  return path;
}

}  // namespace hair4d::testing
