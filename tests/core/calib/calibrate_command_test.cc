// End-to-end: `hair4d calibrate` on a `hair4d synth --rig checkerboard` capture,
// compared with the capture's true rig.json; and its messages on bad input.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "core/calib/extrinsics.h"
#include "core/io/image_io.h"
#include "core/io/rig_json.h"
#include "core/util/file_util.h"
#include "tests/core/calib/synthetic_board.h"
#include "tests/support/temp_dir.h"

namespace hair4d::calib {
namespace {

namespace fs = std::filesystem;
using hair4d::testing::Hair4dBinary;
using hair4d::testing::RunCommand;
using hair4d::testing::TempDir;

// At 320x240 (half the resolution, for test time) the corner noise
// weighs twice as much as at 640x480.
constexpr int kSynthFrames = 24;
constexpr double kMaxPositionError_m = 8e-3;
constexpr double kMaxRotationError_deg = 0.4;
constexpr double kMaxRms_px = 0.3;

TEST(CalibrateCommand, RecoversTheSynthCheckerboardRig) {
  const TempDir tmp;
  const fs::path capture = tmp / "capture";
  const auto synth = RunCommand(Hair4dBinary() + " synth --rig checkerboard --quiet --width 320" +
                                " --height 240 --frames " + std::to_string(kSynthFrames) +
                                " --out " + capture.string());
  ASSERT_EQ(synth.exit_code, 0) << synth.output;
  const fs::path out = tmp / "calib" / "rig.json";
  const auto calibrate = RunCommand(
      Hair4dBinary() + " calibrate --quiet --distortion none --frame-rate 50 --streams " +
      capture.string() + " --cameras cam0,cam1,cam2,cam3 --out " + out.string());
  ASSERT_EQ(calibrate.exit_code, 0) << calibrate.output;
  EXPECT_NE(calibrate.output.find("cam1 - cam2"), std::string::npos) << calibrate.output;

  const Rig truth = ReadRigJson(capture / "rig.json");
  const Rig rig = ReadRigJson(out);
  EXPECT_EQ(rig.frame_rate_hz, 50.0);
  ASSERT_EQ(rig.cameras.size(), truth.cameras.size());
  const Eigen::Matrix3d r0 = truth.cameras[0].R;
  const Eigen::Vector3d t0 = truth.cameras[0].t;
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    ASSERT_EQ(rig.cameras[c].name, truth.cameras[c].name);
    // The true camera with cam0 as the world.
    const Eigen::Matrix3d r = truth.cameras[c].R * r0.transpose();
    const Eigen::Vector3d centre = -r.transpose() * (truth.cameras[c].t - r * t0);
    const double position_error_m = (rig.cameras[c].Center() - centre).norm();
    const double rotation_error_deg = RotationAngleBetween(rig.cameras[c].R, r) * 180.0 / M_PI;
    EXPECT_LE(position_error_m, kMaxPositionError_m) << rig.cameras[c].name;
    EXPECT_LE(rotation_error_deg, kMaxRotationError_deg) << rig.cameras[c].name;
    std::printf("synth %s: position error %.3f mm, rotation error %.4f deg, fx %.2f (%.2f)\n",
                rig.cameras[c].name.c_str(), 1e3 * position_error_m, rotation_error_deg,
                rig.cameras[c].fx, truth.cameras[c].fx);
  }
  const nlohmann::json report = nlohmann::json::parse(ReadFile(tmp / "calib" / "calibration.json"));
  EXPECT_LE(report["bundle_adjustment"]["final_rms_px"].get<double>(), kMaxRms_px);
  for (const auto& camera : report["cameras"]) {
    EXPECT_EQ(camera["frames_with_board"], kSynthFrames) << camera["name"];
  }
}

TEST(CalibrateCommand, EmptyStreamFolderIsReported) {
  const TempDir tmp;
  fs::create_directories(tmp / "streams" / "cam0");
  const auto r = RunCommand(Hair4dBinary() + " calibrate --quiet --cameras cam0 --streams " +
                            (tmp / "streams").string() + " --out " + (tmp / "rig.json").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("error: " + (tmp / "streams" / "cam0").string() +
                          ": no frames for camera cam0"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(tmp / "rig.json"));
}

TEST(CalibrateCommand, CameraThatNeverSeesTheBoardIsReported) {
  const TempDir tmp;
  const CalibrationBoard board;
  const std::vector<Camera> rig = testing::MakeTestRig();
  const std::vector<Eigen::Isometry3d> poses = testing::MakeBoardPoses(board, 5, 12);
  for (const Camera& camera : rig) {
    fs::create_directories(tmp / "streams" / camera.name);
    for (size_t f = 0; f < poses.size(); ++f) {
      const cv::Mat image = camera.name == "cam3"
                                ? cv::Mat(camera.height, camera.width, CV_8UC1, cv::Scalar(110))
                                : testing::RenderBoard(camera, board, poses[f]);
      WriteImage(tmp / "streams" / camera.name / FrameFileName(static_cast<int>(f), ".png"), image);
    }
  }
  const auto r = RunCommand(Hair4dBinary() + " calibrate --quiet --streams " +
                            (tmp / "streams").string() + " --out " + (tmp / "rig.json").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("error: " + (tmp / "streams" / "cam3").string() +
                          ": camera cam3: the board (9x6 inner corners) was found in 0 of 5 "
                          "frames; its intrinsics need at least 4"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(tmp / "rig.json"));
}

TEST(CalibrateCommand, BadOptionsAreReported) {
  const TempDir tmp;
  fs::create_directories(tmp / "streams");
  auto run = [&](const std::string& extra) {
    return RunCommand(Hair4dBinary() + " calibrate --quiet --streams " +
                      (tmp / "streams").string() + " " + extra);
  };
  auto r = run("--distortion fisheye");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("error: --distortion: 'fisheye'; must be none, radial or full"),
            std::string::npos)
      << r.output;
  r = run("--board-cols 8");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("error: board.inner_cols/inner_rows: 8x6 inner corners"),
            std::string::npos)
      << r.output;
  r = run("");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("no camera streams"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace hair4d::calib
