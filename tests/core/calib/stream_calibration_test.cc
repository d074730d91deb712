// CalibrateFromStreams and WriteStreamCalibration on rendered board streams: the frames each
// camera looks at with max_frames, the callbacks, the written rig.json and report, and the
// errors for bad options.
#include "core/calib/stream_calibration.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "core/io/image_io.h"
#include "core/io/rig_json.h"
#include "core/util/error.h"
#include "core/util/file_util.h"
#include "tests/core/calib/synthetic_board.h"
#include "tests/support/temp_dir.h"

namespace hair4d::calib {
namespace {

namespace fs = std::filesystem;

constexpr int kFrames = 10;
constexpr int kMaxFrames = 4;  // every third frame: 0, 3, 6, 9
constexpr int kCameras = 4;
constexpr double kMaxPositionError_m = 1e-3;
constexpr double kMaxRms_px = 0.3;

// cam<i>/%06d.png renderings of kFrames board poses for the test rig.
void WriteStreams(const fs::path& dir) {
  const CalibrationBoard board;
  const std::vector<Eigen::Isometry3d> poses = testing::MakeBoardPoses(board, kFrames, 31);
  for (const Camera& camera : testing::MakeTestRig()) {
    fs::create_directories(dir / camera.name);
    for (int f = 0; f < kFrames; ++f) {
      WriteImage(dir / camera.name / FrameFileName(f, ".png"),
                 testing::RenderBoard(camera, board, poses[f]));
    }
  }
}

TEST(CalibrateFromStreams, LooksAtTheSameEvenlySpacedFramesOfEveryCamera) {
  const hair4d::testing::TempDir tmp;
  WriteStreams(tmp / "streams");
  StreamCalibrationRequest request;
  request.streams = tmp / "streams";
  request.max_frames = kMaxFrames;
  request.rig_path = tmp / "out" / "rig.json";

  std::vector<std::pair<int, std::string>> progress;
  std::vector<CameraDetections> detected;
  StreamCalibrationCallbacks callbacks;
  callbacks.progress = [&](int done, int total, const std::string& camera) {
    EXPECT_EQ(total, kCameras * kMaxFrames);
    progress.emplace_back(done, camera);
  };
  callbacks.detected = [&](const std::vector<CameraDetections>& d) {
    EXPECT_TRUE(detected.empty());
    detected = d;
  };
  const StreamCalibration calibration = CalibrateFromStreams(request, callbacks);

  ASSERT_EQ(progress.size(), static_cast<size_t>(kCameras * kMaxFrames + 1));
  EXPECT_EQ(progress.front(), std::make_pair(0, std::string("cam0")));
  EXPECT_EQ(progress.back(), std::make_pair(kCameras * kMaxFrames, std::string("cam3")));
  ASSERT_EQ(detected.size(), static_cast<size_t>(kCameras));
  for (const CameraDetections& d : detected) {
    EXPECT_EQ(d.frames_read, kMaxFrames) << d.name;
    std::vector<int> frames;
    for (const auto& [frame, corners] : d.corners_px) frames.push_back(frame);
    EXPECT_EQ(frames, (std::vector<int>{0, 3, 6, 9})) << d.name;
  }
  ASSERT_EQ(calibration.streams.size(), static_cast<size_t>(kCameras));
  EXPECT_EQ(calibration.result.board_poses, kMaxFrames);
  EXPECT_LE(calibration.result.bundle_adjustment.final_rms_px, kMaxRms_px);
  EXPECT_EQ(calibration.rig_path, request.rig_path);
  EXPECT_EQ(calibration.report_path, tmp / "out" / "calibration.json");
  EXPECT_FALSE(fs::exists(calibration.rig_path));  // written by WriteStreamCalibration
}

TEST(CalibrateFromStreams, WritesTheRigAndTheReport) {
  const hair4d::testing::TempDir tmp;
  WriteStreams(tmp / "streams");
  StreamCalibrationRequest request;
  request.streams = tmp / "streams";
  request.cameras = {"cam1", "cam0", "cam2", "cam3"};
  request.rig_path = tmp / "out" / "rig.json";
  request.report_path = tmp / "report" / "calib.json";
  request.options.frame_rate_hz = 50.0;
  const StreamCalibration calibration = CalibrateFromStreams(request, {});
  WriteStreamCalibration(calibration);

  const Rig rig = ReadRigJson(request.rig_path);
  EXPECT_EQ(rig.frame_rate_hz, 50.0);
  ASSERT_EQ(rig.cameras.size(), static_cast<size_t>(kCameras));
  EXPECT_EQ(rig.cameras[0].name, "cam1");  // the world frame
  EXPECT_LE(rig.cameras[0].Center().norm(), 1e-9);
  // The distance between cam1 and cam0 is the true one.
  const std::vector<Camera> truth = testing::MakeTestRig();
  EXPECT_NEAR((rig.cameras[1].Center() - rig.cameras[0].Center()).norm(),
              (truth[0].Center() - truth[1].Center()).norm(), kMaxPositionError_m);
  const nlohmann::json report = nlohmann::json::parse(ReadFile(request.report_path));
  EXPECT_EQ(report["rig"], request.rig_path.string());
  ASSERT_EQ(report["cameras"].size(), static_cast<size_t>(kCameras));
  EXPECT_EQ(report["cameras"][0]["name"], "cam1");
  EXPECT_EQ(report["cameras"][0]["frames_with_board"], kFrames);
}

TEST(CalibrateFromStreams, NegativeMaxFramesIsAnOptionsError) {
  const hair4d::testing::TempDir tmp;
  fs::create_directories(tmp / "streams");
  StreamCalibrationRequest request;
  request.streams = tmp / "streams";
  request.max_frames = -1;
  try {
    CalibrateFromStreams(request, {});
    FAIL() << "no error";
  } catch (const OptionsError& e) {
    EXPECT_EQ(std::string(e.what()), "--max-frames: -1; must be >= 0 (0 = all)");
  }
}

TEST(CalibrateFromStreams, BadOptionsAreReportedBeforeTheStreamsAreRead) {
  const hair4d::testing::TempDir tmp;
  StreamCalibrationRequest request;
  request.streams = tmp / "missing";
  request.options.min_shared_frames = 0;
  try {
    CalibrateFromStreams(request, {});
    FAIL() << "no error";
  } catch (const OptionsError& e) {
    EXPECT_EQ(std::string(e.what()), "calibration.min_shared_frames: 0; must be at least 1");
  }
}

TEST(CalibrateFromStreams, CameraThatNeverSeesTheBoardIsNamedAfterTheDetections) {
  const hair4d::testing::TempDir tmp;
  WriteStreams(tmp / "streams");
  for (int f = 0; f < kFrames; ++f) {
    WriteImage(tmp / "streams" / "cam2" / FrameFileName(f, ".png"),
               cv::Mat(testing::kImageHeight, testing::kImageWidth, CV_8UC1, cv::Scalar(110)));
  }
  StreamCalibrationRequest request;
  request.streams = tmp / "streams";
  request.rig_path = tmp / "rig.json";
  bool detected = false;
  StreamCalibrationCallbacks callbacks;
  callbacks.detected = [&](const std::vector<CameraDetections>& d) {
    detected = true;
    EXPECT_TRUE(d[2].corners_px.empty());
  };
  try {
    CalibrateFromStreams(request, callbacks);
    FAIL() << "no error";
  } catch (const CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find((tmp / "streams" / "cam2").string() +
                                         ": camera cam2: the board (9x6 inner corners) was found "
                                         "in 0 of 10 frames"),
              std::string::npos)
        << e.what();
  }
  EXPECT_TRUE(detected);
  EXPECT_FALSE(fs::exists(request.rig_path));
}

}  // namespace
}  // namespace hair4d::calib
