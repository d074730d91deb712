#include "apps/chunk_commands.h"

#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "apps/console.h"
#include "core/io/capture_reader.h"
#include "pipeline/commands.h"
#include "pipeline/merge.h"

namespace hair4d::apps {
namespace {

int RunInfo(const std::string& capture_dir) {
  const CaptureReader capture = CaptureReader::Open(capture_dir);
  const Rig& rig = capture.rig();
  nlohmann::json cameras = nlohmann::json::array();
  for (const Camera& c : rig.cameras) cameras.push_back(c.name);
  const nlohmann::json info = {
      {"capture", std::filesystem::absolute(capture_dir).string()},
      {"frames", capture.frame_count()},
      {"cameras", cameras},
      {"width", rig.cameras.empty() ? 0 : rig.cameras[0].width},
      {"height", rig.cameras.empty() ? 0 : rig.cameras[0].height},
      {"frame_rate_hz", rig.frame_rate_hz},
      {"masks", capture.has_masks()},
      {"groundtruth",
       std::filesystem::is_directory(std::filesystem::path(capture_dir) / "groundtruth")}};
  std::printf("%s\n", info.dump(2).c_str());
  return 0;
}

struct TemplateArgs {
  std::string capture;
  std::string file;
  int frame = 0;
  bool quiet = false;
  PipelineOptions options;
};

int RunTemplate(const TemplateArgs& args) {
  ConsoleReporter console("template", args.quiet);
  const TemplateReport report =
      WriteTemplate(args.capture, args.frame, args.file, args.options, console.Callbacks());
  console.Finish();
  std::printf("template: frame %d, %d vertices, %d triangles, %.1f s\n", report.frame,
              report.vertices, report.triangles, report.seconds);
  std::printf("  template     %s  (ParaView: File > Open)\n", args.file.c_str());
  std::printf("  next         hair4d run --capture %s --frames A:B --template %s --out CHUNK\n",
              args.capture.c_str(), args.file.c_str());
  return 0;
}

struct MergeArgs {
  std::string out;
  std::vector<std::string> chunks;
  bool quiet = false;
  MergeOptions options;
};

int RunMerge(const MergeArgs& args) {
  ConsoleReporter console("merge", args.quiet);
  std::vector<std::filesystem::path> chunks(args.chunks.begin(), args.chunks.end());
  const MergeReport report = MergeChunks(chunks, args.out, args.options, console.Callbacks());
  console.Finish();
  std::printf("merge: %d chunks, frames %d:%d, %d files linked, %d copied\n", report.chunks,
              report.first_frame, report.end_frame, report.linked_files, report.copied_files);
  std::printf("  time series  %s  (ParaView: File > Open, then Play)\n", report.pvd.c_str());
  std::printf("  report       %s (\"chunks\": each chunk's frames)\n", report.journal.c_str());
  std::printf("  next         hair4d strands --out %s; hair4d eval --capture CAPTURE --out %s\n",
              args.out.c_str(), args.out.c_str());
  return 0;
}

}  // namespace

void AddInfoCommand(CLI::App& root, CommandRun* run) {
  auto capture = std::make_shared<std::string>();
  CLI::App* app = root.add_subcommand(
      "info", "A capture's frame count, cameras, image size and frame rate, as JSON on stdout");
  app->add_option("--capture", *capture, "Capture folder (rig.json + one stream per camera)")
      ->required();
  app->callback([capture, run] { *run = [capture] { return RunInfo(*capture); }; });
}

void AddTemplateCommand(CLI::App& root, CommandRun* run) {
  auto args = std::make_shared<TemplateArgs>();
  CLI::App* app = root.add_subcommand(
      "template",
      "The tracking template of one frame, for runs over chunks of a take (run --template)");
  app->add_option("--capture", args->capture, "Capture folder (rig.json + one stream per camera)")
      ->required();
  app->add_option("--out", args->file, "Template file to write (.vtp)")->required();
  app->add_option("--frame", args->frame, "Frame to build it on, >= 0")->capture_default_str();
  app->add_flag("--quiet", args->quiet, "No progress output");
  auto table = std::make_shared<OptionTable>(MakeOptionTable(&args->options, PipelineKnobs::kRun));
  BindOptionTable(app, table);
  app->footer(
      "Reconstructs the frame as a run's first frame and writes the template that run would\n"
      "build (points, triangles, point data vertex_id; docs/FORMATS.md). Give it the options\n"
      "the chunks will run with. Then each chunk: hair4d run --frames A:B --template FILE;\n"
      "its first frame registers the template (rigid, then non-rigid), so every chunk has the\n"
      "same vertices, triangles and ids; hair4d merge joins them.");
  app->callback([args, table, run] { *run = [args] { return RunTemplate(*args); }; });
}

void AddMergeCommand(CLI::App& root, CommandRun* run) {
  auto args = std::make_shared<MergeArgs>();
  CLI::App* app = root.add_subcommand(
      "merge", "Join the output folders of chunks of one take into one output folder");
  app->add_option("--out", args->out, "Output folder of the whole take")->required();
  app->add_option("CHUNKS", args->chunks, "Chunk output folders (hair4d run --template), any order")
      ->required();
  app->add_flag("--allow-partial", args->options.allow_partial,
                "Accept chunks that cover only part of the capture's frames");
  app->add_option("--overlap-frames", args->options.overlap_frames,
                  "Frames each later chunk starts before the previous one ends, blended across "
                  "the seam; >= 0")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app->add_flag("--quiet", args->quiet, "No progress output");
  app->footer(
      "Refuses, naming the folders: a chunk whose run did not finish, chunks of another capture,\n"
      "options or template, a gap or an overlap between chunks, frames of the capture in no\n"
      "chunk. Writes OUT as one `hair4d run` would (per-frame files hard-linked from the\n"
      "chunks; sequence/hair.pvd and points/points.pvd over every frame; OUT/run.json with\n"
      "\"chunks\"), so strands, eval, report and export-usd read it as any output folder.");
  app->callback([args, run] { *run = [args] { return RunMerge(*args); }; });
}

}  // namespace hair4d::apps
