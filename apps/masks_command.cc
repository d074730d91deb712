#include "apps/masks_command.h"

#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "pipeline/frame_range.h"
#include "core/io/capture_reader.h"
#include "core/io/image_io.h"
#include "core/masks/mask_eval.h"
#include "core/masks/plate_mask.h"
#include "core/util/error.h"
#include "core/util/file_util.h"
#include "core/util/progress.h"
#include "core/util/timer.h"

namespace hair4d::apps {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct MasksArgs {
  std::string capture;
  std::string plates;  // default <capture>/plates
  std::string out;     // default <capture>/masks
  std::string frames;
  std::string truth;   // default <capture>/groundtruth/masks, else <capture>/masks
  std::string json_path;
  bool force = false;
  bool eval = false;
  bool quiet = false;
  PlateMaskOptions plate;
  bool no_skin_key = false;
  MaskEvalOptions eval_options;
};

bool IsFile(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

bool IsDir(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}

// True when `dir` holds a PNG anywhere below it.
bool HoldsImages(const fs::path& dir) {
  std::error_code ec;
  if (!IsDir(dir)) return false;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec)) {
    if (it->is_regular_file(ec) && it->path().extension() == ".png") return true;
  }
  return false;
}

// <plates>/<cam>.png (or .jpg), checked against the rig's image size.
cv::Mat ReadPlate(const fs::path& plates, const Camera& cam) {
  fs::path file = plates / (cam.name + ".png");
  if (!IsFile(file) && IsFile(plates / (cam.name + ".jpg"))) file = plates / (cam.name + ".jpg");
  if (!IsFile(file))
    throw IoError(file.string(), "no background plate for camera '" + cam.name +
                                     "' (film the empty rig and save one frame per camera as "
                                     "<plates>/<camera>.png, or give --plates DIR)");
  const cv::Mat plate = ReadColorImage(file);
  if (plate.cols != cam.width || plate.rows != cam.height)
    throw MismatchError(file.string(), "plate is " + std::to_string(plate.cols) + "x" +
                                           std::to_string(plate.rows) + ", rig.json says " +
                                           std::to_string(cam.width) + "x" + std::to_string(cam.height));
  return plate;
}

json ScoresJson(const MaskScores& s) {
  return {{"hair_px", s.hair},
          {"not_hair_px", s.not_hair},
          {"do_not_care_px", s.do_not_care},
          {"true_positive_px", s.true_positive},
          {"false_positive_px", s.false_positive},
          {"false_negative_px", s.false_negative},
          {"false_positive_rate", s.FalsePositiveRate()},
          {"false_negative_rate", s.FalseNegativeRate()},
          {"quality", s.Quality()},
          {"false_share", s.FalseShare()}};
}

json OptionsJson(const PlateMaskOptions& o) {
  return {{"blur_sigma_px", o.blur_sigma_px},
          {"difference_threshold", o.difference_threshold},
          {"skin_key", o.skin_key},
          {"texture_radius_px", o.texture_radius_px},
          {"skin_max_texture", o.skin_max_texture},
          {"skin_r", o.skin_r},
          {"skin_g", o.skin_g},
          {"skin_max_chroma_distance", o.skin_max_chroma_distance},
          {"skin_min_value", o.skin_min_value},
          {"skin_grow_px", o.skin_grow_px},
          {"close_radius_px", o.close_radius_px},
          {"open_radius_px", o.open_radius_px},
          {"min_component_px", o.min_component_px},
          {"max_hole_px", o.max_hole_px}};
}

void PrintScores(const std::string& name, const MaskScores& s) {
  std::printf("  %-8s %10lld %10lld %9.3f%% %9.2f%% %8.3f %9.2f%%\n", name.c_str(),
              static_cast<long long>(s.hair), static_cast<long long>(s.not_hair),
              100.0 * s.FalsePositiveRate(), 100.0 * s.FalseNegativeRate(), s.Quality(),
              100.0 * s.FalseShare());
}

int RunMasks(MasksArgs args) {
  const Timer timer;
  if (args.no_skin_key) args.plate.skin_key = false;
  args.plate.Validate();
  args.eval_options.Validate();
  const fs::path capture_dir = args.capture;
  const fs::path plates = args.plates.empty() ? capture_dir / "plates" : fs::path(args.plates);
  const fs::path capture_masks = capture_dir / "masks";
  const fs::path out = args.out.empty() ? capture_masks : fs::path(args.out);
  const bool into_capture = fs::weakly_canonical(out) == fs::weakly_canonical(capture_masks);

  CaptureReader reader = CaptureReader::Open(capture_dir);
  const Rig& rig = reader.rig();
  const FrameRange range = ParseFrameRange(args.frames, reader.frame_count());
  if (into_capture && range.size() != reader.frame_count())
    throw OptionsError("--frames", "'" + args.frames + "' covers " + std::to_string(range.size()) + " of " +
                                       std::to_string(reader.frame_count()) +
                                       " frames, but masks in " + capture_masks.string() +
                                       " must cover every frame (the capture reader requires it); "
                                       "use --out DIR to look at part of the capture");
  if (HoldsImages(out) && !args.force)
    throw IoError(out.string(), "holds masks already; --force overwrites them (or give another --out)");

  // Ground truth for --eval: read before anything is overwritten.
  fs::path truth_dir;
  if (args.eval) {
    if (!args.truth.empty()) {
      truth_dir = args.truth;
    } else if (IsDir(capture_dir / "groundtruth" / "masks")) {
      truth_dir = capture_dir / "groundtruth" / "masks";
    } else if (!into_capture && IsDir(capture_masks)) {
      truth_dir = capture_masks;
    } else {
      throw IoError((capture_dir / "groundtruth" / "masks").string(),
                    "--eval needs ground-truth masks: none here (synthesise with `hair4d synth "
                    "--no-masks`, give --truth DIR, or write the estimate elsewhere with --out)");
    }
    if (!IsDir(truth_dir)) throw IoError(truth_dir.string(), "no ground-truth mask folder");
  }

  std::vector<cv::Mat> plate_images;
  for (const Camera& cam : rig.cameras) plate_images.push_back(ReadPlate(plates, cam));

  // Estimate everything first when writing over the masks the reader reads.
  const int cams = static_cast<int>(rig.cameras.size());
  for (const Camera& cam : rig.cameras) EnsureWritableDirectory(out / cam.name);
  if (!args.quiet) std::fprintf(stderr, "%s", reader.Describe().c_str());
  Progress progress("masks", range.size(), args.quiet);
  json frames_json = json::array();
  std::vector<MaskScores> per_camera(cams);
  MaskScores total;
  std::vector<std::pair<fs::path, cv::Mat>> pending;  // into the capture: written after reading
  for (int f = range.first; f < range.last; ++f) {
    const FrameSet set = reader.Read(f);
    json frame = {{"frame", f}, {"cameras", json::array()}};
    for (int c = 0; c < cams; ++c) {
      const Camera& cam = rig.cameras[c];
      const PlateMaskResult r = EstimateHairMaskFromPlate(set.images[c], plate_images[c], args.plate);
      json cj = {{"name", cam.name},
                 {"hair_px", r.hair_pixels},
                 {"foreground_px", r.foreground_pixels},
                 {"skin_px", r.skin_pixels}};
      if (args.eval) {
        const fs::path truth_file = truth_dir / cam.name / FrameFileName(f, ".png");
        if (!IsFile(truth_file)) throw IoError(truth_file.string(), "no ground-truth mask for this frame");
        const cv::Mat truth = ReadGrayImage(truth_file);
        if (truth.size() != r.mask.size())
          throw MismatchError(truth_file.string(), "ground-truth mask is " + std::to_string(truth.cols) + "x" +
                                                       std::to_string(truth.rows) + ", image is " +
                                                       std::to_string(r.mask.cols) + "x" +
                                                       std::to_string(r.mask.rows));
        const MaskScores s = EvaluateMask(r.mask, truth, args.eval_options);
        per_camera[c] += s;
        total += s;
        cj["eval"] = ScoresJson(s);
      }
      frame["cameras"].push_back(cj);
      const fs::path file = out / cam.name / FrameFileName(f, ".png");
      if (into_capture) {
        pending.emplace_back(file, r.mask);
      } else {
        WriteImage(file, r.mask);
      }
    }
    frames_json.push_back(frame);
    progress.Update(f - range.first + 1, "frame " + std::to_string(f));
  }
  for (const auto& [file, mask] : pending) WriteImage(file, mask);
  progress.Finish(std::to_string(range.size() * cams) + " masks");

  json report = {{"command", "masks"},
                 {"capture", capture_dir.string()},
                 {"plates", plates.string()},
                 {"out", out.string()},
                 {"frames", json::array({range.first, range.last})},
                 {"options", OptionsJson(args.plate)},
                 {"per_frame", frames_json},
                 {"seconds_total", timer.ElapsedSeconds()}};
  std::printf("masks: wrote %d masks per camera to %s (%.1f s)\n", range.size(), out.string().c_str(),
              timer.ElapsedSeconds());
  if (args.eval) {
    json eval = {{"truth", truth_dir.string()},
                 {"band_px", args.eval_options.band_px},
                 {"definitions",
                  "H, B: truth hair / not hair each eroded by a disc of band_px (the rest is do-not-care); "
                  "A: estimate; false_positive_rate = |B∩A|/|B|; false_negative_rate = |H\\A|/|H|; "
                  "quality = |H∩A|/(|H∩A|+|B∩A|+|H\\A|); false_share = |B∩A|/(|H∩A|+|B∩A|)"},
                 {"total", ScoresJson(total)},
                 {"cameras", json::array()}};
    std::printf("mask evaluation against %s (do-not-care band %d px each side of the boundary)\n",
                truth_dir.string().c_str(), args.eval_options.band_px);
    std::printf("  %-8s %10s %10s %10s %10s %8s %10s\n", "camera", "hair px", "not-hair", "FP rate", "FN rate",
                "quality", "FP share");
    for (int c = 0; c < cams; ++c) {
      PrintScores(rig.cameras[c].name, per_camera[c]);
      json cj = ScoresJson(per_camera[c]);
      cj["name"] = rig.cameras[c].name;
      eval["cameras"].push_back(cj);
    }
    PrintScores("all", total);
    report["eval"] = eval;
  }
  const fs::path json_path = args.json_path.empty() ? out / "masks.json" : fs::path(args.json_path);
  EnsureWritableDirectory(json_path.parent_path().empty() ? fs::path(".") : json_path.parent_path());
  WriteFileAtomically(json_path, report.dump(2) + "\n");
  std::printf("masks: report %s\n", json_path.string().c_str());
  return 0;
}

}  // namespace

void AddMasksCommand(CLI::App& root, CommandRun* run) {
  auto args = std::make_shared<MasksArgs>();
  PlateMaskOptions& p = args->plate;
  CLI::App* app = root.add_subcommand(
      "masks", "Hair masks from a clean background plate per camera (background difference + skin key)");
  app->add_option("--capture", args->capture, "Capture folder (rig.json + one stream per camera)")->required();
  app->add_option("--plates", args->plates,
                  "Folder of background plates, <camera>.png (the empty rig, filmed before the "
                  "subject sits down; default CAPTURE/plates)");
  app->add_option("--out", args->out,
                  "Mask folder to write, <camera>/<frame>.png (default CAPTURE/masks, where "
                  "reconstruct and run read them; then --frames must cover every frame)");
  app->add_option("--frames", args->frames, "Frame range A:B, half-open (default: all)");
  app->add_flag("--force", args->force, "Overwrite masks already in the output folder");
  app->add_flag("--eval", args->eval,
                "Score the masks against ground truth (tri-state: hair, not hair, do-not-care band)");
  app->add_option("--truth", args->truth,
                  "Ground-truth masks for --eval, <camera>/<frame>.png (default "
                  "CAPTURE/groundtruth/masks, else CAPTURE/masks when --out is elsewhere)");
  app->add_option("--band", args->eval_options.band_px,
                  "Do-not-care band of --eval: pixels within this distance of the true boundary, [0, 32]")
      ->capture_default_str();
  app->add_option("--json", args->json_path, "Where to write the report (default OUT/masks.json)");
  app->add_option("--threshold", p.difference_threshold,
                  "Background difference (max channel, grey levels) that is foreground, (0, 255)")
      ->capture_default_str();
  app->add_option("--blur", p.blur_sigma_px, "Gaussian pre-blur of image and plate, pixels, [0, 10]")
      ->capture_default_str();
  app->add_flag("--no-skin-key", args->no_skin_key, "Keep the whole foreground (head + hair)");
  app->add_option("--texture-radius", p.texture_radius_px, "Window radius of the texture measure, pixels")
      ->capture_default_str();
  app->add_option("--skin-max-texture", p.skin_max_texture,
                  "RMS gradient (grey levels/pixel) below which skin-coloured foreground is skin")
      ->capture_default_str();
  app->add_option("--skin-r", p.skin_r, "Skin chromaticity R/(R+G+B) of the colour key")->capture_default_str();
  app->add_option("--skin-g", p.skin_g, "Skin chromaticity G/(R+G+B) of the colour key")->capture_default_str();
  app->add_option("--skin-chroma-distance", p.skin_max_chroma_distance,
                  "Largest (r, g) distance from the key that is skin")
      ->capture_default_str();
  app->add_option("--skin-min-value", p.skin_min_value, "Darker than this max(R,G,B) is never skin")
      ->capture_default_str();
  app->add_option("--skin-grow", p.skin_grow_px, "Growth of the skin key into smooth foreground, pixels")
      ->capture_default_str();
  app->add_option("--close", p.close_radius_px, "Closing disc radius, pixels (0 = none)")->capture_default_str();
  app->add_option("--open", p.open_radius_px, "Opening disc radius, pixels (0 = none)")->capture_default_str();
  app->add_option("--min-component", p.min_component_px, "Drop hair regions smaller than this, pixels")
      ->capture_default_str();
  app->add_option("--max-hole", p.max_hole_px, "Fill enclosed holes smaller than this, pixels")
      ->capture_default_str();
  app->add_flag("--quiet", args->quiet, "No progress output");
  app->footer(
      "Writes OUT/<camera>/<frame>.png (255 = hair) and OUT/masks.json (options, pixel counts per\n"
      "frame and camera, and with --eval the false-positive / false-negative rates and quality).\n"
      "Method and knobs: docs/FORMATS.md (hair masks) and core/masks/plate_mask.h.");
  app->callback([args, run] { *run = [args] { return RunMasks(*args); }; });
}

}  // namespace hair4d::apps
