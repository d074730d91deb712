#include "apps/synth_command.h"

#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include "core/util/error.h"
#include "core/util/progress.h"
#include "data/synth/capture_writer.h"

namespace hair4d::apps {
namespace {

struct SynthArgs {
  std::string preset = "demo";
  std::string rig = "front";
  std::optional<int> strands;  // default: the preset's
  std::string head_motion = "slow";
  // Override the head motion preset's fields when set.
  std::optional<double> yaw_deg, yaw_hz, nod_deg, nod_hz;
  std::string video;
  bool quiet = false;
  synth::SynthCaptureOptions options;  // the other flags bind to its fields
};

synth::RigPreset ParseRig(const std::string& name) {
  if (name == "front") return synth::RigPreset::kFront;
  if (name == "back") return synth::RigPreset::kBack;
  if (name == "checkerboard") return synth::RigPreset::kCheckerboard;
  throw OptionsError("--rig", "'" + name + "' is not one of front, back, checkerboard");
}

synth::VideoFormat ParseVideo(const std::string& name) {
  if (name.empty()) return synth::VideoFormat::kNone;
  if (name == "mp4") return synth::VideoFormat::kMp4;
  if (name == "avi") return synth::VideoFormat::kAvi;
  throw OptionsError("--video", "'" + name + "' is not one of mp4, avi");
}

void CheckRange(const std::optional<double>& value, const std::string& flag, double lo, double hi,
                const std::string& unit) {
  if (!value || (*value >= lo && *value <= hi)) return;
  std::ostringstream s;
  s << *value << " is outside [" << lo << ", " << hi << "] " << unit;
  throw OptionsError(flag, s.str());
}

// The head motion of --head-motion with --yaw-deg, --yaw-hz, --nod-deg, --nod-hz over it.
synth::HeadMotionOptions HeadMotion(const SynthArgs& args) {
  synth::HeadMotionOptions m = synth::HeadMotionPresetOptions(
      synth::ParseHeadMotionPreset(args.head_motion, "--head-motion"));
  CheckRange(args.yaw_deg, "--yaw-deg", 0, 60, "deg");
  CheckRange(args.yaw_hz, "--yaw-hz", 0, 5, "Hz");
  CheckRange(args.nod_deg, "--nod-deg", 0, 30, "deg");
  CheckRange(args.nod_hz, "--nod-hz", 0, 5, "Hz");
  if (args.yaw_deg) m.yaw_amplitude_rad = *args.yaw_deg * M_PI / 180.0;
  if (args.yaw_hz) m.yaw_frequency_hz = *args.yaw_hz;
  if (args.nod_deg) m.nod_amplitude_rad = *args.nod_deg * M_PI / 180.0;
  if (args.nod_hz) m.nod_frequency_hz = *args.nod_hz;
  return m;
}

int RunSynth(const SynthArgs& args) {
  synth::SynthCaptureOptions options = args.options;
  synth::ApplyHairPreset(args.preset, &options);
  options.rig = ParseRig(args.rig);
  options.motion = HeadMotion(args);
  if (args.strands) {
    if (*args.strands < 100 || *args.strands > 30000)
      throw OptionsError("--strands", std::to_string(*args.strands) + " is outside [100, 30000]");
    options.hair.strand_count = *args.strands;
  }
  options.video = ParseVideo(args.video);
  options.Validate();

  Progress progress("synth", options.frames, args.quiet);
  const synth::SynthCaptureSummary summary =
      synth::WriteSynthCapture(options, [&](int done, int total) {
        progress.Update(done, "frame " + std::to_string(done) + "/" + std::to_string(total));
      });
  progress.Finish(std::to_string(summary.frames_rendered) + " rendered, " +
                  std::to_string(summary.frames_skipped) + " already present");
  std::printf("synth: wrote %s (%d frames, %d rendered, %d skipped, %.1f s)\n",
              options.out_dir.string().c_str(), summary.frames_total, summary.frames_rendered,
              summary.frames_skipped, summary.seconds);
  return 0;
}

}  // namespace

void AddSynthCommand(CLI::App& root, CommandRun* run) {
  auto args = std::make_shared<SynthArgs>();
  CLI::App* app = root.add_subcommand(
      "synth", "Render a synthetic hair capture: 4 cameras at 100 fps, masks and ground truth");
  app->add_option("--out", args->options.out_dir,
                  "Output capture folder (created; must be empty or a capture "
                  "from the same options, which is then resumed)")
      ->required();
  app->add_option("--preset", args->preset,
                  "Hairstyle: demo (wavy, 10,000 strands), straight, wavy, curly")
      ->check(CLI::IsMember({"demo", "straight", "wavy", "curly"}))
      ->capture_default_str();
  app->add_option("--rig", args->rig,
                  "Cameras: front (4 views around the face), back (the same rig behind the head, "
                  "most hair), checkerboard (front rig filming a moving 9x6 board, 25 mm squares)")
      ->check(CLI::IsMember({"front", "back", "checkerboard"}))
      ->capture_default_str();
  app->add_option("--frames", args->options.frames, "Number of frames at 100 fps, 1-100000")
      ->capture_default_str();
  app->add_option("--strands", args->strands, "Number of strands, 100-30000 (default 10000)");
  app->add_option("--seed", args->options.hair.seed,
                  "Random seed of the hairstyle and noise (same seed, same "
                  "capture, byte for byte)")
      ->capture_default_str();
  app->add_option("--width", args->options.width,
                  "Image width in pixels, 16-8192 (focal length scales with it)")
      ->capture_default_str();
  app->add_option("--height", args->options.height, "Image height in pixels, 16-8192")
      ->capture_default_str();
  app->add_option("--noise", args->options.render.noise_sigma,
                  "Gaussian sensor noise sigma in grey levels, 0-50")
      ->capture_default_str();
  app->add_option("--noise-grain", args->options.render.noise_grain_px,
                  "Noise correlation length in pixels (Gaussian sigma of the blurred noise, "
                  "rescaled to --noise), 0-8; 0 = white")
      ->capture_default_str();
  app->add_flag("--motion-blur", args->options.motion_blur,
                "Average 5 sub-frame renders over 40% of the frame interval (ground truth stays "
                "at the frame time)");
  app->add_option("--video", args->video,
                  "Write colour as OUT/<cam>.mp4 (mp4v) or .avi (MJPG) instead of PNG folders; "
                  "masks and ground truth stay files")
      ->check(CLI::IsMember({"mp4", "avi"}));
  app->add_flag("--plates", args->options.background_plates,
                "Also write OUT/plates/<cam>.png: the empty scene without head and hair (a clean "
                "background plate, for `hair4d masks`)");
  app->add_flag("--no-masks", args->options.masks_in_groundtruth,
                "Write the true hair masks to OUT/groundtruth/masks/ instead of OUT/masks/, so the "
                "capture has no masks, like a lab's");
  app->add_option("--head-motion", args->head_motion,
                  "Head motion: slow (yaw 12 deg at 0.7 Hz, nod 5 deg at 1.1 Hz) or fast (yaw 45 "
                  "deg at 1 Hz, peak 283 deg/s; nod 15 deg at 1.3 Hz)")
      ->check(CLI::IsMember({"slow", "fast"}))
      ->capture_default_str();
  app->add_option("--yaw-deg", args->yaw_deg,
                  "Yaw amplitude in degrees, 0-60 (default: the head motion's)");
  app->add_option("--yaw-hz", args->yaw_hz,
                  "Yaw frequency in Hz, 0-5 (default: the head motion's)");
  app->add_option("--nod-deg", args->nod_deg,
                  "Nod amplitude in degrees, 0-30 (default: the head motion's)");
  app->add_option("--nod-hz", args->nod_hz,
                  "Nod frequency in Hz, 0-5 (default: the head motion's)");
  app->add_flag("--quiet", args->quiet, "No progress output on stderr");
  app->footer(
      "Writes OUT/rig.json, OUT/<cam>/<frame>.png, OUT/masks/<cam>/<frame>.png (255 = hair),\n"
      "OUT/groundtruth/depth/<cam>/<frame>.exr (Z metres, strand_id, hair),\n"
      "OUT/groundtruth/orientation/<cam>/<frame>.exr, OUT/groundtruth/strands/<frame>.vtp\n"
      "(ParaView), OUT/groundtruth/head/<frame>.json (true head pose: R, t_m of world_from_head,\n"
      "angular velocity) and OUT/groundtruth/scene.json. Frames whose files all exist are\n"
      "skipped (the head pose is still written), so an interrupted run continues where it\n"
      "stopped. World frame: metres, y up, head centre at the origin at rest; the head yaws\n"
      "about the neck by 12 deg and nods by 5 deg (slow), or 45 and 15 deg (fast), unless\n"
      "--yaw-deg etc. say otherwise.");
  app->callback([args, run] { *run = [args] { return RunSynth(*args); }; });
}

}  // namespace hair4d::apps
