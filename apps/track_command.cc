#include "apps/track_command.h"

#include <cstdio>
#include <memory>

#include "apps/console.h"
#include "apps/strands_command.h"
#include "core/util/timer.h"
#include "pipeline/commands.h"

namespace hair4d::apps {
namespace {

void PrintSequenceSummary(const std::string& out, const RunReport& report) {
  std::printf(
      "  sequence     %s/sequence/hair_NNNNNN.vtp (one template: same vertices and triangles"
      " in every frame)\n",
      out.c_str());
  std::printf("  time series  %s  (ParaView: File > Open, then Play)\n", report.pvd.c_str());
  std::printf("  key-frames   %d (frame 0 and re-registrations; field data 'key_frame')\n",
              report.key_frames);
  std::printf("  report       %s\n", report.journal.c_str());
  if (report.loop.stopped) std::printf("stopped; run the same command to resume\n");
}

struct TrackCommandArgs {
  std::string recon;
  std::string frames;
  bool quiet = false;
  PipelineOptions options;
};

int RunTrack(const TrackCommandArgs& args) {
  ConsoleReporter console("track", args.quiet);
  const RunReport report = Track(args.recon, args.frames, args.options, console.Callbacks());
  console.Finish();
  std::printf("track: %d frames tracked", report.tracked);
  if (report.tracked > 0) std::printf(", %.2f s per frame", report.loop.seconds / report.tracked);
  std::printf(", peak memory %.0f MB\n", PeakResidentBytes() / 1e6);
  PrintSequenceSummary(args.recon, report);
  return report.loop.stopped ? 130 : 0;
}

struct RunCommandArgs {
  std::string capture;
  std::string out;
  std::string frames;
  bool quiet = false;
  PipelineOptions options;
};

int RunAll(const RunCommandArgs& args) {
  ConsoleReporter console("run", args.quiet);
  const RunReport report =
      Run(args.capture, args.out, args.frames, args.options, console.Callbacks());
  console.Finish();
  std::printf("run: %d frames, %d reconstructed now", report.loop.frames, report.reconstructed);
  if (report.reconstructed > 0) {
    std::printf(", %.2f s per frame", report.loop.seconds / report.reconstructed);
  }
  std::printf(", peak memory %.0f MB\n", PeakResidentBytes() / 1e6);
  std::printf("  depth maps   %s/depth/<camera>/NNNNNN.exr\n", args.out.c_str());
  std::printf("  meshes       %s/meshes/NNNNNN.vtp (independent per frame)\n", args.out.c_str());
  if (args.options.reconstruct.directions) {
    std::printf("  directions   %s/direction/<camera>/NNNNNN.exr (3D strand tangents)\n",
                args.out.c_str());
    std::printf("  points       %s/points/points.pvd  (oriented points; ParaView)\n",
                args.out.c_str());
  }
  if (report.strands) PrintStrandSummary(args.out, report.strand_pass);
  PrintSequenceSummary(args.out, report);
  return report.loop.stopped ? 130 : 0;
}

void AddCommonOptions(CLI::App* app, std::string* frames, bool* quiet) {
  app->add_option("--frames", *frames, "Frame range A:B, half-open (default: all)");
  app->add_flag("--quiet", *quiet, "No progress output");
}

void AddTemplateOption(CLI::App* app, PipelineOptions* options) {
  app->add_option("--template", options->template_file,
                  "Track this template file (hair4d template) instead of one built on the first "
                  "frame; for chunks of one take");
  app->add_option("--head-poses", options->head_pose_file,
                  "Head poses to use instead of the head stage (head/head_pose.json of `hair4d "
                  "head`); with --template, those of the take's head pass");
}

}  // namespace

void AddTrackCommand(CLI::App& root, CommandRun* run) {
  auto args = std::make_shared<TrackCommandArgs>();
  CLI::App* app = root.add_subcommand(
      "track", "Track one template mesh through a reconstruction: a coherent VTK time series");
  app->add_option("--recon", args->recon, "Reconstruction folder written by `hair4d reconstruct`")
      ->required();
  AddCommonOptions(app, &args->frames, &args->quiet);
  AddTemplateOption(app, &args->options);
  auto table =
      std::make_shared<OptionTable>(MakeOptionTable(&args->options, PipelineKnobs::kTrack));
  BindOptionTable(app, table);
  app->footer(
      "Writes RECON/sequence/hair_NNNNNN.vtp (points, triangles; point data vertex_id, normal,\n"
      "confidence, velocity in m/s; field data frame, time_s, key_frame, segment) and\n"
      "RECON/sequence/hair.pvd (timesteps in seconds), plus RECON/track.json. A killed run\n"
      "resumes from RECON/sequence/tracker_state.bin with the same results.");
  app->callback([args, table, run] { *run = [args] { return RunTrack(*args); }; });
}

void AddRunCommand(CLI::App& root, CommandRun* run) {
  auto args = std::make_shared<RunCommandArgs>();
  CLI::App* app = root.add_subcommand(
      "run", "Reconstruct and track in one streaming pass: capture folder to VTK mesh sequence");
  app->add_option("--capture", args->capture, "Capture folder (rig.json + one stream per camera)")
      ->required();
  app->add_option("--out", args->out, "Output folder; a killed run resumes without redoing frames")
      ->required();
  AddCommonOptions(app, &args->frames, &args->quiet);
  AddTemplateOption(app, &args->options);
  auto table = std::make_shared<OptionTable>(MakeOptionTable(&args->options, PipelineKnobs::kRun));
  BindOptionTable(app, table);
  app->footer(
      "The options of `reconstruct` and `track` in one pass; Ctrl-C stops after the\n"
      "frame in progress, and the same command resumes.");
  app->callback([args, table, run] { *run = [args] { return RunAll(*args); }; });
}

}  // namespace hair4d::apps
