#include "apps/strands_command.h"

#include <cstdio>
#include <memory>

#include "apps/console.h"
#include "core/util/timer.h"
#include "pipeline/strand_pass.h"

namespace hair4d::apps {
namespace {

struct StrandsCommandArgs {
  std::string out;
  std::string frames;
  bool quiet = false;
  PipelineOptions options;
};

int RunStrands(const StrandsCommandArgs& args) {
  ConsoleReporter console("strands", args.quiet);
  const StrandPassReport report =
      RunStrandPass(args.out, args.frames, args.options, console.Callbacks());
  console.Finish();
  std::printf("strands: %d frames written now", report.written);
  if (report.written > 0) std::printf(", %.2f s per frame", report.loop.seconds / report.written);
  std::printf(", peak memory %.0f MB\n", PeakResidentBytes() / 1e6);
  PrintStrandSummary(args.out, report);
  if (report.loop.stopped) std::printf("stopped; run the same command to resume\n");
  return report.loop.stopped ? 130 : 0;
}

}  // namespace

void PrintStrandSummary(const std::string& out, const StrandPassReport& report) {
  std::printf(
      "  strands      %s/strands/strands_NNNNNN.vtp (%d strands, %d active at the last "
      "frame; %d frames without strands)\n",
      out.c_str(), report.strands, report.active, report.empty_frames);
  std::printf("  time series  %s  (ParaView: File > Open, then Play; colour by strand_id)\n",
              report.pvd.c_str());
  if (!report.usd.empty()) {
    std::printf("  USD          %s  (Blender: File > Import > Universal Scene Description)\n",
                report.usd.c_str());
  }
}

void AddStrandsCommand(CLI::App& root, CommandRun* run) {
  auto args = std::make_shared<StrandsCommandArgs>();
  CLI::App* app = root.add_subcommand(
      "strands", "Hair strands with ids that last through the sequence, from an output folder");
  app->add_option("--out", args->out,
                  "Output folder of `hair4d run` or `hair4d reconstruct` (needs points/)")
      ->required();
  app->add_option("--frames", args->frames, "Frame range A:B, half-open (default: all)");
  app->add_flag("--quiet", args->quiet, "No progress output");
  auto table =
      std::make_shared<OptionTable>(MakeOptionTable(&args->options, PipelineKnobs::kStrands));
  BindOptionTable(app, table);
  app->footer(
      "Reads OUT/points/NNNNNN.vtp and, when tracked, OUT/sequence/hair_NNNNNN.vtp (the strands\n"
      "move with the template). Writes OUT/strands/strands_NNNNNN.vtp (polylines; point data\n"
      "strand_id, direction, confidence, velocity in m/s; cell data strand_id, active),\n"
      "OUT/strands/strands.pvd and OUT/strands.json. A killed run resumes to the same files.");
  app->callback([args, table, run] { *run = [args] { return RunStrands(*args); }; });
}

}  // namespace hair4d::apps
