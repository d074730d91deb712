#include "apps/masks_command.h"

#include <cstdio>
#include <memory>
#include <string>

#include "core/util/progress.h"
#include "pipeline/masks.h"

namespace hair4d::apps {

namespace {

struct MasksArgs {
  MasksRequest request;
  bool quiet = false;
};

void PrintScores(const std::string& name, const MaskScores& s) {
  std::printf("  %-8s %10lld %10lld %9.3f%% %9.2f%% %8.3f %9.2f%%\n", name.c_str(),
              static_cast<long long>(s.hair), static_cast<long long>(s.not_hair),
              100.0 * s.FalsePositiveRate(), 100.0 * s.FalseNegativeRate(), s.Quality(),
              100.0 * s.FalseShare());
}

int RunMasks(const MasksArgs& args) {
  std::unique_ptr<Progress> progress;
  RunCallbacks callbacks;
  callbacks.info = [&](const std::string& text) {
    if (!args.quiet) std::fprintf(stderr, "%s", text.c_str());
  };
  callbacks.progress = [&](int done, int total, int frame) {
    if (!progress) progress = std::make_unique<Progress>("masks", total, args.quiet);
    if (done > 0) progress->Update(done, "frame " + std::to_string(frame));
  };
  const MasksReport report = MakeMasks(args.request, callbacks);
  const int cams = static_cast<int>(report.cameras.size());
  if (progress) progress->Finish(std::to_string(report.range.size() * cams) + " masks");
  std::printf("masks: wrote %d masks per camera to %s (%.1f s)\n", report.range.size(),
              report.out.string().c_str(), report.seconds);
  if (report.eval) {
    std::printf("mask evaluation against %s (do-not-care band %d px each side of the boundary)\n",
                report.eval->truth.string().c_str(), args.request.eval_options.band_px);
    std::printf("  %-8s %10s %10s %10s %10s %8s %10s\n", "camera", "hair px", "not-hair", "FP rate",
                "FN rate", "quality", "FP share");
    for (int c = 0; c < cams; ++c) PrintScores(report.cameras[c], report.eval->per_camera[c]);
    PrintScores("all", report.eval->total);
  }
  WriteMasksReport(report);
  std::printf("masks: report %s\n", report.json_path.string().c_str());
  return 0;
}

}  // namespace

void AddMasksCommand(CLI::App& root, CommandRun* run) {
  auto args = std::make_shared<MasksArgs>();
  MasksRequest& r = args->request;
  PlateMaskOptions& p = r.plate;
  CLI::App* app = root.add_subcommand(
      "masks",
      "Hair masks from a clean background plate per camera (background difference + skin key)");
  app->add_option("--capture", r.capture, "Capture folder (rig.json + one stream per camera)")
      ->required();
  app->add_option("--plates", r.plates,
                  "Folder of background plates, <camera>.png (the empty rig, filmed before the "
                  "subject sits down; default CAPTURE/plates)");
  app->add_option("--out", r.out,
                  "Mask folder to write, <camera>/<frame>.png (default CAPTURE/masks, where "
                  "reconstruct and run read them; then --frames must cover every frame)");
  app->add_option("--frames", r.frames, "Frame range A:B, half-open (default: all)");
  app->add_flag("--force", r.force, "Overwrite masks already in the output folder");
  app->add_flag(
      "--eval", r.eval,
      "Score the masks against ground truth (tri-state: hair, not hair, do-not-care band)");
  app->add_option("--truth", r.truth,
                  "Ground-truth masks for --eval, <camera>/<frame>.png (default "
                  "CAPTURE/groundtruth/masks, else CAPTURE/masks when --out is elsewhere)");
  app->add_option(
         "--band", r.eval_options.band_px,
         "Do-not-care band of --eval: pixels within this distance of the true boundary, [0, 32]")
      ->capture_default_str();
  app->add_option("--json", r.json_path, "Where to write the report (default OUT/masks.json)");
  app->add_option("--threshold", p.difference_threshold,
                  "Background difference (max channel, grey levels) that is foreground, (0, 255)")
      ->capture_default_str();
  app->add_option("--blur", p.blur_sigma_px,
                  "Gaussian pre-blur of image and plate, pixels, [0, 10]")
      ->capture_default_str();
  app->add_flag_callback(
      "--no-skin-key", [&p] { p.skin_key = false; }, "Keep the whole foreground (head + hair)");
  app->add_option("--texture-radius", p.texture_radius_px,
                  "Window radius of the texture measure, pixels")
      ->capture_default_str();
  app->add_option("--skin-max-texture", p.skin_max_texture,
                  "RMS gradient (grey levels/pixel) below which skin-coloured foreground is skin")
      ->capture_default_str();
  app->add_option("--skin-r", p.skin_r, "Skin chromaticity R/(R+G+B) of the colour key")
      ->capture_default_str();
  app->add_option("--skin-g", p.skin_g, "Skin chromaticity G/(R+G+B) of the colour key")
      ->capture_default_str();
  app->add_option("--skin-chroma-distance", p.skin_max_chroma_distance,
                  "Largest (r, g) distance from the key that is skin")
      ->capture_default_str();
  app->add_option("--skin-min-value", p.skin_min_value, "Darker than this max(R,G,B) is never skin")
      ->capture_default_str();
  app->add_option("--skin-grow", p.skin_grow_px,
                  "Growth of the skin key into smooth foreground, pixels")
      ->capture_default_str();
  app->add_option("--close", p.close_radius_px, "Closing disc radius, pixels (0 = none)")
      ->capture_default_str();
  app->add_option("--open", p.open_radius_px, "Opening disc radius, pixels (0 = none)")
      ->capture_default_str();
  app->add_option("--min-component", p.min_component_pixels,
                  "Drop hair regions smaller than this, pixels")
      ->capture_default_str();
  app->add_option("--max-hole", p.max_hole_pixels, "Fill enclosed holes smaller than this, pixels")
      ->capture_default_str();
  app->add_flag("--quiet", args->quiet, "No progress output");
  app->footer(
      "Writes OUT/<camera>/<frame>.png (255 = hair) and OUT/masks.json (options, pixel counts per\n"
      "frame and camera, and with --eval the false-positive / false-negative rates and quality).\n"
      "Method and knobs: docs/FORMATS.md (hair masks) and core/masks/plate_mask.h.");
  app->callback([args, run] { *run = [args] { return RunMasks(*args); }; });
}

}  // namespace hair4d::apps
