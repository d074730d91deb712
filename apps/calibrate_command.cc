#include "apps/calibrate_command.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/calib/calibration.h"
#include "core/calib/calibration_io.h"
#include "core/io/rig_json.h"
#include "core/util/error.h"
#include "core/util/progress.h"

namespace hair4d::apps {
namespace fs = std::filesystem;

namespace {

struct CalibrateArgs {
  std::string streams;
  std::vector<std::string> cameras;
  std::string out = "rig.json";
  std::string report;
  int max_frames = 0;  // frames per camera looked at, evenly spaced; 0 = all
  bool quiet = false;
  calib::CalibrationOptions options;  // the flags bind to its fields
};

calib::RobustLoss ParseLoss(const std::string& name) {
  if (name == "huber") return calib::RobustLoss::kHuber;
  if (name == "cauchy") return calib::RobustLoss::kCauchy;
  if (name == "none") return calib::RobustLoss::kNone;
  throw OptionsError("--robust-loss", "'" + name + "'; must be huber, cauchy or none");
}

int RunCalibrate(const CalibrateArgs& args) {
  const calib::CalibrationOptions& options = args.options;
  if (args.max_frames < 0) {
    throw OptionsError("--max-frames", std::to_string(args.max_frames) + "; must be >= 0 (0 = all)");
  }
  options.Validate();

  const fs::path out(args.out);
  const fs::path report_path =
      args.report.empty() ? out.parent_path() / "calibration.json" : fs::path(args.report);
  const std::vector<calib::CameraStream> streams =
      calib::FindCameraStreams(args.streams, args.cameras);

  // With --max-frames, every camera looks at the same evenly spaced frames.
  int step = 1;
  int min_count = 0;
  for (const calib::CameraStream& s : streams) {
    if (s.frame_count > 0) min_count = min_count == 0 ? s.frame_count : std::min(min_count, s.frame_count);
  }
  if (args.max_frames > 0 && min_count > args.max_frames) {
    step = (min_count + args.max_frames - 1) / args.max_frames;
  }
  int total = 0;
  for (const calib::CameraStream& s : streams) {
    const int frames = s.frame_count > 0 ? (s.frame_count + step - 1) / step : 0;
    total += args.max_frames > 0 ? std::min(frames, args.max_frames) : frames;
  }

  Progress progress("calibrate: corners", std::max(total, 1), args.quiet);
  std::vector<calib::CameraDetections> detections;
  int done_before = 0;
  const calib::CornerDetectionOptions detection_options;
  for (const calib::CameraStream& s : streams) {
    detections.push_back(calib::DetectBoardInStream(
        s, options.board, detection_options, step, args.max_frames,
        [&](int done) { progress.Update(std::min(done_before + done, total), s.camera); }));
    done_before += detections.back().frames_read;
  }
  progress.Finish();
  for (const calib::CameraDetections& d : detections) {
    Info(d.name + ": board in " + std::to_string(d.corners_px.size()) + " of " +
         std::to_string(d.frames_read) + " frames");
  }

  if (!args.quiet) Info("calibrate: intrinsics, extrinsics, bundle adjustment");
  const calib::CalibrationResult result = calib::CalibrateRig(detections, options);
  const calib::BundleAdjustmentSummary& ba = result.bundle_adjustment;
  if (!ba.converged) Warn("bundle adjustment did not converge: " + ba.termination);

  std::printf("camera   board/frames       fx       fy       cx       cy   init.rms  final.rms\n");
  std::printf("                              px       px       px       px         px         px\n");
  for (size_t c = 0; c < result.cameras.size(); ++c) {
    const calib::CameraCalibrationSummary& s = result.cameras[c];
    const Camera& cam = result.rig.cameras[c];
    std::printf("%-8s %5d/%-6d %8.2f %8.2f %8.2f %8.2f %10.3f %10.3f\n", s.name.c_str(),
                s.frames_with_board, s.frames_read, cam.fx, cam.fy, cam.cx, cam.cy,
                s.intrinsics_rms_px, s.final_rms_px);
  }
  std::printf("\nbaselines (distance between camera centres)\n");
  for (const calib::Baseline& b : result.baselines) {
    std::printf("  %s - %s  %.4f m\n", result.rig.cameras[b.camera_a].name.c_str(),
                result.rig.cameras[b.camera_b].name.c_str(), b.length_m);
  }
  std::printf("\nbundle adjustment: %d board poses, rms %.3f -> %.3f px, %d iterations (%s)\n",
              result.board_poses, ba.initial_rms_px, ba.final_rms_px, ba.iterations,
              ba.termination.c_str());

  WriteRigJson(result.rig, out);
  calib::WriteCalibrationReport(report_path, result, options, streams, out);
  std::printf("calibrate: wrote %s and %s\n", out.string().c_str(), report_path.string().c_str());
  return 0;
}

}  // namespace

void AddCalibrateCommand(CLI::App& root, CommandRun* run) {
  auto args = std::make_shared<CalibrateArgs>();
  CLI::App* app = root.add_subcommand(
      "calibrate", "Calibrate the rig from checkerboard streams (bundle adjustment) -> rig.json");
  app->add_option("--streams", args->streams,
                  "Folder with one %06d.png frame folder or one .mp4/.avi video per camera")
      ->required();
  app->add_option("--cameras", args->cameras,
                  "Camera names, comma-separated, in rig order; the first is the world frame "
                  "(default: every stream in --streams, sorted)")
      ->delimiter(',');
  calib::CalibrationOptions& o = args->options;
  app->add_option("--board-cols", o.board.inner_cols, "Inner corners along a board row")
      ->capture_default_str();
  app->add_option("--board-rows", o.board.inner_rows, "Inner corners along a board column")
      ->capture_default_str();
  app->add_option("--square-size", o.board.square_m, "Board square side, metres")
      ->capture_default_str();
  app->add_option("--out", args->out, "rig.json to write")->capture_default_str();
  app->add_option("--report", args->report,
                  "Calibration report to write (default: calibration.json beside --out)");
  app->add_option("--frame-rate", o.frame_rate_hz, "Frame rate written to rig.json, Hz")
      ->capture_default_str();
  app->add_option_function<std::string>(
      "--distortion",
      [&o](const std::string& name) {
        const auto model = calib::ParseDistortionModel(name);
        if (!model) throw OptionsError("--distortion", "'" + name + "'; must be none, radial or full");
        o.distortion = *model;
      },
      "Distortion estimated: none, radial (k1, k2; the default) or full (k1 k2 p1 p2 k3)");
  app->add_option_function<std::string>(
      "--robust-loss",
      [&o](const std::string& name) { o.bundle_adjustment.loss = ParseLoss(name); },
      "Bundle adjustment loss: huber (the default), cauchy, none");
  app->add_option("--robust-loss-px", o.bundle_adjustment.loss_scale_px,
                  "Residual where the robust loss bends, pixels")
      ->capture_default_str();
  app->add_option("--max-frames", args->max_frames,
                  "Look at most at this many frames per camera, evenly spaced (0 = all)")
      ->capture_default_str();
  app->add_option("--min-shared-frames", o.min_shared_frames,
                  "Frames two cameras must both see the board in to be linked")
      ->capture_default_str();
  app->add_flag("--quiet", args->quiet, "No progress output");
  app->footer(
      "Writes rig.json (cameras in --cameras order, the first at R = I, t = 0) and a report\n"
      "with per-camera RMS reprojection errors, baselines and the bundle adjustment summary.\n"
      "The board's square (-1, -1), diagonally outside the first inner corner, must be black.");
  app->callback([args, run] { *run = [args] { return RunCalibrate(*args); }; });
}

}  // namespace hair4d::apps
