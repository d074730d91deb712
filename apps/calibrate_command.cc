#include "apps/calibrate_command.h"

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "core/calib/stream_calibration.h"
#include "core/util/error.h"
#include "core/util/progress.h"

namespace hair4d::apps {

namespace {

struct CalibrateArgs {
  calib::StreamCalibrationRequest request;  // the flags bind to its fields
  bool quiet = false;
};

calib::RobustLoss ParseLoss(const std::string& name) {
  if (name == "huber") return calib::RobustLoss::kHuber;
  if (name == "cauchy") return calib::RobustLoss::kCauchy;
  if (name == "none") return calib::RobustLoss::kNone;
  throw OptionsError("--robust-loss", "'" + name + "'; must be huber, cauchy or none");
}

void PrintCalibration(const calib::CalibrationResult& result) {
  std::printf("camera   board/frames       fx       fy       cx       cy   init.rms  final.rms\n");
  std::printf(
      "                              px       px       px       px         px         px\n");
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
  const calib::BundleAdjustmentSummary& ba = result.bundle_adjustment;
  std::printf("\nbundle adjustment: %d board poses, rms %.3f -> %.3f px, %d iterations (%s)\n",
              result.board_poses, ba.initial_rms_px, ba.final_rms_px, ba.iterations,
              ba.termination.c_str());
}

int RunCalibrate(const CalibrateArgs& args) {
  std::unique_ptr<Progress> progress;
  calib::StreamCalibrationCallbacks callbacks;
  callbacks.progress = [&](int done, int total, const std::string& camera) {
    if (!progress) progress = std::make_unique<Progress>("calibrate: corners", total, args.quiet);
    if (done > 0) progress->Update(done, camera);
  };
  callbacks.detected = [&](const std::vector<calib::CameraDetections>& detections) {
    if (progress) progress->Finish();
    for (const calib::CameraDetections& d : detections) {
      Info(d.name + ": board in " + std::to_string(d.corners_px.size()) + " of " +
           std::to_string(d.frames_read) + " frames");
    }
    if (!args.quiet) Info("calibrate: intrinsics, extrinsics, bundle adjustment");
  };
  callbacks.warn = [](const std::string& text) { Warn(text); };
  const calib::StreamCalibration calibration = calib::CalibrateFromStreams(args.request, callbacks);
  PrintCalibration(calibration.result);
  calib::WriteStreamCalibration(calibration);
  std::printf("calibrate: wrote %s and %s\n", calibration.rig_path.string().c_str(),
              calibration.report_path.string().c_str());
  return 0;
}

}  // namespace

void AddCalibrateCommand(CLI::App& root, CommandRun* run) {
  auto args = std::make_shared<CalibrateArgs>();
  CLI::App* app = root.add_subcommand(
      "calibrate", "Calibrate the rig from checkerboard streams (bundle adjustment) -> rig.json");
  calib::StreamCalibrationRequest& r = args->request;
  app->add_option("--streams", r.streams,
                  "Folder with one %06d.png frame folder or one .mp4/.avi video per camera")
      ->required();
  app->add_option("--cameras", r.cameras,
                  "Camera names, comma-separated, in rig order; the first is the world frame "
                  "(default: every stream in --streams, sorted)")
      ->delimiter(',');
  calib::CalibrationOptions& o = r.options;
  app->add_option("--board-cols", o.board.inner_cols, "Inner corners along a board row")
      ->capture_default_str();
  app->add_option("--board-rows", o.board.inner_rows, "Inner corners along a board column")
      ->capture_default_str();
  app->add_option("--square-size", o.board.square_m, "Board square side, metres")
      ->capture_default_str();
  app->add_option("--out", r.rig_path, "rig.json to write")->default_str(r.rig_path.string());
  app->add_option("--report", r.report_path,
                  "Calibration report to write (default: calibration.json beside --out)");
  app->add_option("--frame-rate", o.frame_rate_hz, "Frame rate written to rig.json, Hz")
      ->capture_default_str();
  app->add_option_function<std::string>(
      "--distortion",
      [o = &o](const std::string& name) {
        const auto model = calib::ParseDistortionModel(name);
        if (!model)
          throw OptionsError("--distortion", "'" + name + "'; must be none, radial or full");
        o->distortion = *model;
      },
      "Distortion estimated: none, radial (k1, k2; the default) or full (k1 k2 p1 p2 k3)");
  app->add_option_function<std::string>(
      "--robust-loss",
      [o = &o](const std::string& name) { o->bundle_adjustment.loss = ParseLoss(name); },
      "Bundle adjustment loss: huber (the default), cauchy, none");
  app->add_option("--robust-loss-px", o.bundle_adjustment.loss_scale_px,
                  "Residual where the robust loss bends, pixels")
      ->capture_default_str();
  app->add_option("--max-frames", r.max_frames,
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
