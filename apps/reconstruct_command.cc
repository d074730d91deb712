#include "apps/reconstruct_command.h"

#include <cstdio>
#include <memory>

#include "apps/console.h"
#include "core/util/timer.h"
#include "pipeline/commands.h"

namespace hair4d::apps {

namespace {

struct ReconstructArgs {
  std::string capture;
  std::string out;
  std::string frames;
  bool quiet = false;
  PipelineOptions options;
};

int RunReconstruct(const ReconstructArgs& args) {
  ConsoleReporter console("reconstruct", args.quiet);
  const RunReport report =
      Reconstruct(args.capture, args.out, args.frames, args.options, console.Callbacks());
  console.Finish();
  const int computed = report.reconstructed;
  std::printf("reconstruct: %d frames computed, %d already done (resumed)", computed,
              report.loop.skipped);
  if (computed > 0) std::printf(", %.2f s per frame", report.loop.seconds / computed);
  std::printf(", peak memory %.0f MB\n", PeakResidentBytes() / 1e6);
  if (report.loop.stopped) std::printf("reconstruct: stopped; run the same command to resume\n");
  if (report.warnings > 0) {
    std::printf("reconstruct: %d warnings (see %s)\n", report.warnings, report.journal.c_str());
  }
  std::printf("  depth maps   %s/depth/<camera>/NNNNNN.exr\n", args.out.c_str());
  std::printf("  meshes       %s/meshes/NNNNNN.vtp  (ParaView)\n", args.out.c_str());
  if (args.options.reconstruct.directions) {
    std::printf("  directions   %s/direction/<camera>/NNNNNN.exr (3D strand tangents)\n",
                args.out.c_str());
    std::printf("  points       %s/points/points.pvd  (oriented points; ParaView)\n",
                args.out.c_str());
  }
  if (args.options.reconstruct.save_orientation) {
    std::printf("  orientation  %s/orientation/<camera>/NNNNNN.exr and .png previews\n",
                args.out.c_str());
  }
  std::printf("  report       %s\n", report.journal.c_str());
  return report.loop.stopped ? 130 : 0;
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
  // The table points into *args, which the callback below keeps alive.
  auto table =
      std::make_shared<OptionTable>(MakeOptionTable(&args->options, PipelineKnobs::kReconstruct));
  BindOptionTable(app, table);
  app->footer(
      "Streams frames (memory bounded by one frame), shows progress, records per-stage seconds\n"
      "and per-frame figures in OUT/run.json, and skips frames already finished there.\n"
      "Ctrl-C stops after the frame in progress; the same command resumes.");
  app->callback([args, table, run] { *run = [args] { return RunReconstruct(*args); }; });
}

}  // namespace hair4d::apps
