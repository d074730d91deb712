#include "apps/head_command.h"

#include <cstdio>
#include <memory>

#include "apps/console.h"
#include "core/util/timer.h"
#include "pipeline/head_pass.h"

namespace hair4d::apps {
namespace {

struct HeadCommandArgs {
  std::string out;
  std::string frames;
  bool quiet = false;
  PipelineOptions options;
  HeadPassInput input;
};

int RunHead(const HeadCommandArgs& args) {
  ConsoleReporter console("head", args.quiet);
  const HeadPassReport report =
      RunHeadPass(args.out, args.frames, args.options, console.Callbacks(), args.input);
  console.Finish();
  const int written = report.with_pose + report.without_pose;
  std::printf(
      "head: %d frames written now (%d with a pose, %d where no view saw the head, %d "
      "anchors), %.3f s per frame, peak memory %.0f MB\n",
      written, report.with_pose, report.without_pose, report.anchors, report.seconds_per_frame,
      PeakResidentBytes() / 1e6);
  std::printf("  poses        %s (per frame: R, t_m = world_from_head, ess, confidence)\n",
              report.pose_file.c_str());
  std::printf("  time series  %s  (ParaView: File > Open, then Play, beside sequence/hair.pvd)\n",
              report.pvd.c_str());
  if (report.loop.stopped) std::printf("stopped; run the same command to resume\n");
  return report.loop.stopped ? 130 : 0;
}

}  // namespace

void AddHeadCommand(CLI::App& root, CommandRun* run) {
  auto args = std::make_shared<HeadCommandArgs>();
  CLI::App* app = root.add_subcommand(
      "head",
      "The head's rigid pose per frame (a particle filter over the views), from an "
      "output folder");
  app->add_option("--out", args->out,
                  "Output folder of `hair4d run` or `hair4d reconstruct` (needs depth/); with "
                  "--template, any folder")
      ->required();
  app->add_option("--capture", args->input.capture,
                  "Capture folder; with --template (otherwise OUT/run.json names it)");
  app->add_option("--template", args->input.template_file,
                  "Start from this template file (hair4d template) at its frame instead of "
                  "OUT/depth/: a take's head track for its chunks (run --head-poses)");
  app->add_option("--frames", args->frames, "Frame range A:B, half-open (default: all)");
  app->add_flag("--quiet", args->quiet, "No progress output");
  auto table = std::make_shared<OptionTable>(MakeOptionTable(&args->options, PipelineKnobs::kHead));
  BindOptionTable(app, table);
  app->footer(
      "Reads the capture's images and masks and OUT/depth/<cam>/NNNNNN.exr (the appearance\n"
      "samples of the head proxy). Writes OUT/head/head_pose.json (per frame: R, t_m of\n"
      "world_from_head, whose frame is the proxy's centre and the world's axes at the first\n"
      "frame; ess, confidence, views used and empty), OUT/head/head_NNNNNN.vtp (the proxy\n"
      "ellipsoid moved by the pose), OUT/head/head.pvd and OUT/head.json. The same seed gives\n"
      "the same poses; a killed run resumes to the same files.\n"
      "With --capture C --template T: one head track over the take from T's frame, before\n"
      "its chunks run; each chunk then runs `hair4d run --frames A:B --template T\n"
      "--head-poses OUT/head/head_pose.json`, so their head poses, head anchors and template\n"
      "registrations share the one track (workflow/Snakefile does this).");
  app->callback([args, table, run] { *run = [args] { return RunHead(*args); }; });
}

}  // namespace hair4d::apps
