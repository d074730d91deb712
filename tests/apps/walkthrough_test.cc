// The real-capture walk-through of README ("From a lab's recordings to a mesh
// sequence"), end to end at a small size: four .mp4 streams and a checkerboard
// recording made by `hair4d synth`, background plates, `hair4d calibrate` ->
// rig.json, `hair4d masks` from the plates (scored against the true masks),
// then `hair4d run` with the calibrated rig and the estimated masks. The depth
// maps are compared with the true depth: depth is z along the camera axis, so it
// does not depend on the calibrated rig's world frame.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "core/io/exr_map.h"
#include "tests/support/temp_dir.h"

namespace hair4d {
namespace {

namespace fs = std::filesystem;
using testing::CommandResult;
using testing::RunCommand;

// Small enough for < 60 s; 320x240 is the smallest size the board test calibrates at.
const char* const kSize = " --width 320 --height 240";
constexpr int kBoardFrames = 24;
constexpr int kFrames = 2;
// Bounds, with margin over what the chain gives
// (docs/notes/2026-12-14-hair-masks-and-walkthrough.md).
constexpr double kMinMaskQuality = 0.8;
// Per-pixel depth error mostly measures which hair layer a pixel sees: the
// pipeline with the true rig and true masks has a median of 16.5 mm at 640x480
// (docs/BENCHMARKS.md, walk-through); this chain gives ~21 mm at 320x240. A rig whose scale is
// off by 6% would add ~30 mm.
constexpr double kMaxMedianDepthError_m = 30e-3;
// Calibrated distances between camera centres against the true rig's: 24 board
// frames at 320x240 pin positions to a few mm (docs/notes/2026-12-14-calibration.md:
// 4.2 mm with 30 frames at 640x480); a wrong scale of 1% moves them by ~5 mm.
constexpr double kMaxBaselineError_m = 6e-3;
constexpr double kMinValidShare = 0.2;

using testing::Hair4d;

nlohmann::json ReadJson(const fs::path& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

// Camera centres C = -R^T t of a rig.json, in camera order.
std::vector<std::array<double, 3>> Centres(const nlohmann::json& rig) {
  std::vector<std::array<double, 3>> centres;
  for (const auto& cam : rig["cameras"]) {
    std::array<double, 3> c{};
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k)
        c[i] -= cam["R"][k * 3 + i].get<double>() * cam["t"][k].get<double>();
    centres.push_back(c);
  }
  return centres;
}

double Distance(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                   (a[2] - b[2]) * (a[2] - b[2]));
}

TEST(Walkthrough, VideosAndCheckerboardThroughCalibrateMasksAndRun) {
  testing::TempDir dir;
  const fs::path lab = dir.path() / "lab";
  const fs::path board = lab / "board", capture = lab / "capture", recon = lab / "recon";

  // 1. The recordings: a checkerboard and the subject, one .mp4 per camera, plus plates.
  CommandResult r =
      RunCommand(Hair4d("synth --rig checkerboard --video mp4 --quiet --frames " +
                        std::to_string(kBoardFrames) + kSize + " --out " + board.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = RunCommand(Hair4d(
      "synth --preset demo --video mp4 --plates --no-masks --strands 3000 --quiet --frames " +
      std::to_string(kFrames) + kSize + " --out " + capture.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (int c = 0; c < 4; ++c) {
    const std::string cam = "cam" + std::to_string(c);
    EXPECT_TRUE(fs::is_regular_file(board / (cam + ".mp4"))) << cam;
    EXPECT_TRUE(fs::is_regular_file(capture / (cam + ".mp4"))) << cam;
    EXPECT_TRUE(fs::is_regular_file(capture / "plates" / (cam + ".png"))) << cam;
  }
  ASSERT_FALSE(fs::exists(capture / "masks")) << "--no-masks must leave the capture without masks";

  // 2. Calibrate; the calibrated rig replaces the capture's rig.json.
  fs::remove(capture / "rig.json");
  r = RunCommand(Hair4d("calibrate --streams " + board.string() +
                        " --board-cols 9 --board-rows 6 --square-size 0.025 --quiet --out " +
                        (capture / "rig.json").string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ASSERT_TRUE(fs::is_regular_file(capture / "rig.json"));
  const auto calibrated = Centres(ReadJson(capture / "rig.json"));
  const auto truth = Centres(ReadJson(board / "rig.json"));
  ASSERT_EQ(calibrated.size(), truth.size());
  for (size_t a = 0; a < truth.size(); ++a)
    for (size_t b = a + 1; b < truth.size(); ++b)
      EXPECT_NEAR(Distance(calibrated[a], calibrated[b]), Distance(truth[a], truth[b]),
                  kMaxBaselineError_m)
          << "baseline cam" << a << " - cam" << b;

  // 3. Masks from the plates, scored against the true masks.
  r = RunCommand(Hair4d("masks --capture " + capture.string() + " --eval --quiet"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("mask evaluation"), std::string::npos) << r.output;
  const nlohmann::json report = ReadJson(capture / "masks" / "masks.json");
  const double quality = report["eval"]["total"]["quality"];
  EXPECT_GE(quality, kMinMaskQuality) << r.output;
  for (int c = 0; c < 4; ++c)
    for (int f = 0; f < kFrames; ++f)
      EXPECT_TRUE(fs::is_regular_file(capture / "masks" / ("cam" + std::to_string(c)) /
                                      (std::string("00000") + std::to_string(f) + ".png")));

  // 4. Run: reconstruct and track with the calibrated rig and the estimated masks.
  r = RunCommand(
      Hair4d("run --capture " + capture.string() + " --out " + recon.string() + " --quiet"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::is_regular_file(recon / "sequence" / "hair.pvd"));
  for (int f = 0; f < kFrames; ++f) {
    const std::string name = std::string("00000") + std::to_string(f) + ".exr";
    const ExrImage depth = ReadExr(recon / "depth" / "cam0" / name);
    const ExrImage truth = ReadExr(capture / "groundtruth" / "depth" / "cam0" / name);
    const cv::Mat& z = depth.Channel("Z", name);
    const cv::Mat& z_true = truth.Channel("Z", name);
    const cv::Mat& hair = truth.Channel("hair", name);
    std::vector<double> errors;
    int hair_pixels = 0;
    for (int y = 0; y < z.rows; ++y) {
      for (int x = 0; x < z.cols; ++x) {
        if (hair.at<float>(y, x) < 0.5f) continue;
        ++hair_pixels;
        const float a = z.at<float>(y, x), b = z_true.at<float>(y, x);
        if (std::isfinite(a) && std::isfinite(b)) errors.push_back(std::fabs(a - b));
      }
    }
    ASSERT_GT(hair_pixels, 0);
    EXPECT_GE(static_cast<double>(errors.size()) / hair_pixels, kMinValidShare) << "frame " << f;
    ASSERT_FALSE(errors.empty());
    std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
    EXPECT_LE(errors[errors.size() / 2], kMaxMedianDepthError_m) << "frame " << f;
  }
}

TEST(Walkthrough, MasksNamesAMissingOrWrongSizePlate) {
  testing::TempDir dir;
  const fs::path capture = dir.path() / "capture";
  CommandResult r =
      RunCommand(Hair4d("synth --preset demo --no-masks --strands 500 --quiet --frames 1"
                        " --width 64 --height 48 --out " +
                        capture.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = RunCommand(Hair4d("masks --capture " + capture.string() + " --quiet"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("error: " + (capture / "plates" / "cam0.png").string() +
                          ": no background plate for camera 'cam0'"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(capture / "masks" / "cam0" / "000000.png"));

  // A plate of the wrong size.
  fs::create_directories(capture / "plates");
  for (int c = 0; c < 4; ++c)
    cv::imwrite((capture / "plates" / ("cam" + std::to_string(c) + ".png")).string(),
                cv::Mat(c == 2 ? 40 : 48, 64, CV_8UC3, cv::Scalar(90, 80, 70)));
  r = RunCommand(Hair4d("masks --capture " + capture.string() + " --quiet"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("error: " + (capture / "plates" / "cam2.png").string() +
                          ": plate is 64x40, rig.json says 64x48"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(capture / "masks" / "cam0" / "000000.png"));
}

}  // namespace
}  // namespace hair4d
