#include "apps/report_command.h"

#include <cstdio>
#include <memory>
#include <string>

#include "core/util/progress.h"
#include "pipeline/run_report.h"

namespace hair4d::apps {
namespace {

struct ReportArgs {
  std::string out;
  std::string html;
  bool quiet = false;
  ReportOptions options;
};

int RunReport(ReportArgs args) {
  args.options.html = args.html;
  RunCallbacks callbacks;
  callbacks.info = [&](const std::string& text) {
    if (!args.quiet) Info(text);
  };
  callbacks.warn = [](const std::string& text) { Warn(text); };
  const ReportSummary summary = WriteRunReport(args.out, args.options, callbacks);
  std::printf("report: wrote %s (%zu pictures of %zu frames%s)\n", summary.html.string().c_str(),
              summary.thumbnails.size(), summary.frames.size(),
              summary.evaluated ? ", with eval.json" : "; no eval.json");
  std::printf("  open it in a web browser: file://%s\n",
              std::filesystem::absolute(summary.html).lexically_normal().string().c_str());
  return 0;
}

}  // namespace

void AddReportCommand(CLI::App& root, CommandRun* run) {
  auto args = std::make_shared<ReportArgs>();
  ReportOptions& o = args->options;
  CLI::App* app = root.add_subcommand(
      "report", "One HTML page of an output folder with figures, OUT/report/index.html");
  app->add_option("OUT", args->out, "Output folder of `hair4d run` or `reconstruct` (run.json)")
      ->required();
  app->add_option("--html", args->html,
                  "The page to write; its pictures go into its folder (default: "
                  "OUT/report/index.html)");
  app->add_option("--python", o.python,
                  "Python with matplotlib (default: $HAIR4D_PYTHON, else the .venv of "
                  "scripts/setup.sh, else python3)");
  app->add_option("--thumbnail-frames", o.thumbnail_frames,
                  "Frames with pictures: the first, the last and evenly between, [1, 100]")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  app->add_flag("--quiet", args->quiet, "Say only where the page is");
  app->footer(
      "The page: the run (capture, frames, command, version, warnings), seconds per frame by\n"
      "stage and peak memory (run.json, track.json, strands.json), accuracy, the tracked\n"
      "sequence and the strands against the truth (eval.json, when `hair4d eval` wrote it),\n"
      "chunk boundaries (run.json `chunks`), and pictures of the chosen frames: each reference\n"
      "view's depth map (turbo colour map over its range), the orientation preview\n"
      "(--save-orientation) and eval's error images, 320 px wide. Figures are drawn by\n"
      "scripts/run_report.py with matplotlib (installed by scripts/setup.sh). The folder holds\n"
      "everything the page shows; no JavaScript, no network. Format: docs/FORMATS.md.");
  app->callback([args, run] { *run = [args] { return RunReport(*args); }; });
}

}  // namespace hair4d::apps
