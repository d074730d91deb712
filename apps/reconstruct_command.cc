#include "apps/reconstruct_command.h"

#include <cstdio>
#include <memory>

#include "apps/frame_range.h"
#include "apps/run_journal.h"
#include "apps/stereo_cli.h"
#include "core/util/file_util.h"
#include "core/util/progress.h"
#include "core/util/timer.h"

namespace hair4d::apps {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct ReconstructArgs {
  std::string capture;
  std::string out;
  std::string frames;
  bool quiet = false;
  StereoArgs stereo;
};

int RunReconstruct(const ReconstructArgs& args) {
  CaptureReader capture = CaptureReader::Open(args.capture);
  const FrameRange range = ParseFrameRange(args.frames, capture.frame_count());
  ReconstructionWriter writer(&capture, args.out, args.stereo);
  json options = StereoArgsJson(args.stereo);
  options["capture"] = fs::absolute(args.capture).string();
  RunJournal journal(args.out, "reconstruct", options);
  if (!args.quiet) Info(capture.Describe());

  Progress progress("reconstruct", range.size(), args.quiet);
  int done = 0, skipped = 0, no_hair = 0;
  Timer timer;
  for (int f = range.first; f < range.last; ++f) {
    if (journal.IsFinished(f, writer.Outputs(f))) {
      ++skipped;
    } else {
      ReconstructionWriter::FrameResult result = writer.Process(f);
      for (const std::string& w : result.warnings) {
        journal.AddWarning(w);
        Warn(w);
        ++no_hair;
      }
      journal.RecordFrame(f, result.figures);
    }
    progress.Update(++done, "frame " + std::to_string(f));
  }
  progress.Finish();
  journal.Save();

  const int computed = range.size() - skipped;
  std::printf("reconstruct: %d frames computed, %d already done (resumed)", computed, skipped);
  if (computed > 0) std::printf(", %.2f s per frame", timer.ElapsedSeconds() / computed);
  std::printf(", peak memory %.0f MB\n", PeakResidentBytes() / 1e6);
  if (no_hair > 0) std::printf("reconstruct: %d warnings (see %s)\n", no_hair, journal.path().c_str());
  std::printf("  depth maps   %s/depth/<camera>/NNNNNN.exr\n", args.out.c_str());
  std::printf("  meshes       %s/meshes/NNNNNN.vtp  (ParaView)\n", args.out.c_str());
  if (args.stereo.save_orientation) {
    std::printf("  orientation  %s/orientation/<camera>/NNNNNN.exr and .png previews\n",
                args.out.c_str());
  }
  std::printf("  report       %s\n", journal.path().c_str());
  return 0;
}

}  // namespace

void AddReconstructCommand(CLI::App& root, CommandRun* run) {
  auto args = std::make_shared<ReconstructArgs>();
  CLI::App* app = root.add_subcommand(
      "reconstruct",
      "Per-frame depth maps (OpenEXR), orientation fields and meshes (VTK) from a capture");
  app->add_option("--capture", args->capture, "Capture folder (rig.json + one stream per camera)")
      ->required();
  app->add_option("--out", args->out, "Output folder; a killed run resumes from its run.json")
      ->required();
  app->add_option("--frames", args->frames, "Frame range A:B, half-open (default: all)");
  app->add_flag("--quiet", args->quiet, "No progress output");
  AddStereoOptions(app, &args->stereo);
  app->footer(
      "Streams frames (memory bounded by one frame), shows progress, records per-stage seconds\n"
      "and per-frame figures in OUT/run.json, and skips frames already finished there.");
  app->callback([args, run] { *run = [args] { return RunReconstruct(*args); }; });
}

}  // namespace hair4d::apps
