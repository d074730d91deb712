#include "apps/export_usd_command.h"

#include <cstdio>
#include <memory>
#include <string>

#include "core/util/progress.h"
#include "pipeline/strands_usd.h"

namespace hair4d::apps {
namespace {

struct ExportUsdArgs {
  std::string out;
  std::string world_up = "+y";
  bool quiet = false;
  UsdExportOptions options;
};

int RunExportUsd(ExportUsdArgs args) {
  args.options.world_up = args.world_up == "-y" ? WorldUp::kMinusY : WorldUp::kPlusY;
  std::unique_ptr<Progress> progress;
  RunCallbacks callbacks;
  callbacks.progress = [&](int done, int total, int frame) {
    if (!progress) progress = std::make_unique<Progress>("export-usd", total, args.quiet);
    progress->Update(done, "frame " + std::to_string(frame));
  };
  callbacks.info = [&](const std::string& text) {
    if (!args.quiet) Info(text);
  };
  callbacks.warn = [](const std::string& text) { Warn(text); };
  const UsdExportReport report = ExportStrandsUsd(args.out, args.options, callbacks);
  if (progress) progress->Finish(std::to_string(report.frames) + " frames");
  std::printf("export-usd: wrote %s: %d strands, %d frames at %g fps (Python %s)\n",
              report.usd.string().c_str(), report.strands, report.frames, report.frame_rate_hz,
              report.python.c_str());
  std::printf("  Blender: File > Import > Universal Scene Description (.usd*), then Play\n");
  return 0;
}

}  // namespace

void AddExportUsdCommand(CLI::App& root, CommandRun* run) {
  auto args = std::make_shared<ExportUsdArgs>();
  UsdExportOptions& o = args->options;
  CLI::App* app = root.add_subcommand(
      "export-usd", "Write an output folder's strands as one USD stage, OUT/strands/strands.usd");
  app->add_option("OUT", args->out, "Output folder with strands/strands_NNNNNN.vtp")->required();
  app->add_option("--python", o.python,
                  "Python with usd-core (default: $HAIR4D_PYTHON, else the .venv of "
                  "scripts/setup.sh, else python3)");
  app->add_option("--frame-rate-hz", o.frame_rate_hz,
                  "Time codes per second, > 0; 0 = rig.json's of the capture OUT/run.json names")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app->add_option("--width-m", o.width_m, "Drawn strand width, metres, (0, 0.01]")
      ->check(CLI::PositiveNumber & CLI::Range(0.0, 0.01))
      ->capture_default_str();
  app->add_option("--world-up", args->world_up,
                  "World axis that points up: +y (synthetic head frame) or -y (a calibrated "
                  "rig's first camera)")
      ->check(CLI::IsMember({"+y", "-y"}))
      ->capture_default_str();
  app->add_flag("--quiet", args->quiet, "No progress output");
  app->footer(
      "Every strands file becomes one time sample (time code = frame number) of one linear\n"
      "BasisCurves prim, /Hair/Strands, holding every strand id of the sequence; a strand not\n"
      "yet born is drawn with width 0. Binary USD (crate), metres, upAxis Y. Written by\n"
      "scripts/strands_usd.py with Pixar's USD library (usd-core, installed by scripts/setup.sh)\n"
      "under a temporary name, then renamed. Format: docs/FORMATS.md (strands.usd).");
  app->callback([args, run] { *run = [args] { return RunExportUsd(*args); }; });
}

}  // namespace hair4d::apps
