#include "core/calib/calibration.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <random>

#include "core/calib/calibration_io.h"
#include "core/io/image_io.h"
#include "core/io/rig_json.h"
#include "core/util/error.h"
#include "core/util/file_util.h"
#include "tests/core/calib/synthetic_board.h"
#include "tests/support/temp_dir.h"

namespace hair4d::calib {
namespace {

namespace fs = std::filesystem;
using testing::MakeBoardPoses;
using testing::MakeTestRig;
using testing::ProjectCorners;
using testing::RenderBoard;

// The issue's targets for the rig from rendered images.
constexpr double kMaxPositionError_m = 1e-3;
constexpr double kMaxRotationError_deg = 0.1;
constexpr double kMaxRms_px = 0.3;
constexpr int kRenderedFrames = 10;
constexpr double kMaxVideoCornerError_px = 0.5;  // MJPG compression

// `truth` expressed with camera `reference` as the world (R = I, t = 0).
std::vector<Camera> InReferenceFrame(const std::vector<Camera>& truth, int reference) {
  std::vector<Camera> out = truth;
  const Eigen::Matrix3d r0 = truth[reference].R;
  const Eigen::Vector3d t0 = truth[reference].t;
  for (Camera& c : out) {
    // X_c = R_c X_w + t_c, X_w = R0^T (X_0 - t0)
    const Eigen::Matrix3d r = c.R * r0.transpose();
    c.t = c.t - r * t0;
    c.R = r;
  }
  return out;
}

// Writes cam<i>/%06d.png renderings of `poses` for every camera of `rig`.
void WriteRenderedStreams(const fs::path& dir, const std::vector<Camera>& rig,
                          const CalibrationBoard& board,
                          const std::vector<Eigen::Isometry3d>& poses) {
  for (const Camera& camera : rig) {
    fs::create_directories(dir / camera.name);
    for (size_t f = 0; f < poses.size(); ++f) {
      WriteImage(dir / camera.name / FrameFileName(static_cast<int>(f), ".png"),
                 RenderBoard(camera, board, poses[f]));
    }
  }
}

void ExpectRigNear(const Rig& rig, const std::vector<Camera>& truth_world) {
  const std::vector<Camera> truth = InReferenceFrame(truth_world, 0);
  ASSERT_EQ(rig.cameras.size(), truth.size());
  for (size_t c = 0; c < truth.size(); ++c) {
    const double position_error_m = (rig.cameras[c].Center() - truth[c].Center()).norm();
    const double rotation_error_deg =
        RotationAngleBetween(rig.cameras[c].R, truth[c].R) * 180.0 / M_PI;
    EXPECT_LE(position_error_m, kMaxPositionError_m) << truth[c].name;
    EXPECT_LE(rotation_error_deg, kMaxRotationError_deg) << truth[c].name;
    std::printf("pipeline %s: position error %.3f mm, rotation error %.4f deg, fx %.2f (%.2f)\n",
                truth[c].name.c_str(), 1e3 * position_error_m, rotation_error_deg,
                rig.cameras[c].fx, truth[c].fx);
  }
}

TEST(CalibrateRig, RigFromRenderedBoardImagesMeetsIssueTargets) {
  const hair4d::testing::TempDir tmp;
  const CalibrationBoard board;
  const std::vector<Camera> truth = MakeTestRig();
  WriteRenderedStreams(tmp.path(), truth, board, MakeBoardPoses(board, kRenderedFrames, 31));

  const std::vector<CameraStream> streams = FindCameraStreams(tmp.path(), {});
  ASSERT_EQ(streams.size(), 4u);
  EXPECT_EQ(streams[0].camera, "cam0");
  EXPECT_EQ(streams[3].frame_count, kRenderedFrames);
  std::vector<CameraDetections> detections;
  for (const CameraStream& s : streams) {
    detections.push_back(DetectBoardInStream(s, board, CornerDetectionOptions(), 1, 0, nullptr));
    EXPECT_EQ(detections.back().corners_px.size(), static_cast<size_t>(kRenderedFrames));
    EXPECT_EQ(detections.back().width, 640);
  }
  CalibrationOptions options;
  options.distortion = DistortionModel::kNone;
  const CalibrationResult result = CalibrateRig(detections, options);
  EXPECT_LE(result.bundle_adjustment.final_rms_px, kMaxRms_px);
  EXPECT_TRUE(result.bundle_adjustment.converged) << result.bundle_adjustment.termination;
  ExpectRigNear(result.rig, truth);
  EXPECT_EQ(result.board_poses, kRenderedFrames);
  EXPECT_EQ(result.links.size(), 3u);
  std::printf("pipeline: rms %.3f -> %.3f px\n", result.bundle_adjustment.initial_rms_px,
              result.bundle_adjustment.final_rms_px);
  ValidateRig(result.rig, "calibrated rig");

  // Baselines are the distances between the true centres.
  ASSERT_EQ(result.baselines.size(), 6u);
  for (const Baseline& b : result.baselines) {
    EXPECT_NEAR(b.length_m, (truth[b.camera_a].Center() - truth[b.camera_b].Center()).norm(),
                2 * kMaxPositionError_m);
  }

  // The report names every camera and parses back.
  const fs::path report = tmp / "calibration.json";
  WriteCalibrationReport(report, result, options, streams, tmp / "rig.json");
  const nlohmann::json j = nlohmann::json::parse(ReadFile(report));
  EXPECT_EQ(j["format_version"], 1);
  ASSERT_EQ(j["cameras"].size(), 4u);
  EXPECT_EQ(j["cameras"][2]["name"], "cam2");
  EXPECT_EQ(j["baselines"].size(), 6u);
  EXPECT_NEAR(j["bundle_adjustment"]["final_rms_px"].get<double>(),
              result.bundle_adjustment.final_rms_px, 1e-12);
}

// Detections made by projecting the board, for the rules that need no images.
CameraDetections ProjectedDetections(const Camera& camera, const CalibrationBoard& board,
                                     const std::vector<Eigen::Isometry3d>& poses, int first,
                                     int last) {
  CameraDetections d;
  d.name = camera.name;
  d.source = "streams/" + camera.name;
  d.width = camera.width;
  d.height = camera.height;
  d.frames_read = static_cast<int>(poses.size());
  for (int f = first; f < last; ++f) d.corners_px[f] = ProjectCorners(camera, board, poses[f]);
  return d;
}

TEST(CalibrateRig, CameraWithoutTheBoardIsNamedInTheError) {
  const CalibrationBoard board;
  const std::vector<Camera> rig = MakeTestRig();
  const std::vector<Eigen::Isometry3d> poses = MakeBoardPoses(board, 8, 2);
  std::vector<CameraDetections> detections;
  for (int c = 0; c < 3; ++c) detections.push_back(ProjectedDetections(rig[c], board, poses, 0, 8));
  detections.push_back(ProjectedDetections(rig[3], board, poses, 0, 0));
  try {
    CalibrateRig(detections, CalibrationOptions());
    FAIL() << "no error";
  } catch (const CalibrationError& e) {
    EXPECT_STREQ(e.what(),
                 "streams/cam3: camera cam3: the board (9x6 inner corners) was found in 0 of 8 "
                 "frames; its intrinsics need at least 4");
  }
}

TEST(CalibrateRig, CameraSharingTooFewFramesCannotBeLinked) {
  const CalibrationBoard board;
  const std::vector<Camera> rig = MakeTestRig();
  const std::vector<Eigen::Isometry3d> poses = MakeBoardPoses(board, 16, 4);
  std::vector<CameraDetections> detections;
  for (int c = 0; c < 3; ++c) detections.push_back(ProjectedDetections(rig[c], board, poses, 0, 9));
  // cam3 sees the board only in frame 8 together with the others.
  detections.push_back(ProjectedDetections(rig[3], board, poses, 8, 16));
  try {
    CalibrateRig(detections, CalibrationOptions());
    FAIL() << "no error";
  } catch (const CalibrationError& e) {
    EXPECT_STREQ(e.what(),
                 "streams/cam3: sees the board in at most 1 frames together with a camera "
                 "already linked to the reference streams/cam0; linking needs at least 2 shared "
                 "frames");
  }
}

TEST(CalibrateRig, ExactProjectionsGiveTheExactRig) {
  const CalibrationBoard board;
  const std::vector<Camera> rig = MakeTestRig();
  const std::vector<Eigen::Isometry3d> poses = MakeBoardPoses(board, 12, 8);
  std::vector<CameraDetections> detections;
  for (const Camera& c : rig) detections.push_back(ProjectedDetections(c, board, poses, 0, 12));
  CalibrationOptions options;
  options.distortion = DistortionModel::kNone;
  const CalibrationResult result = CalibrateRig(detections, options);
  EXPECT_LE(result.bundle_adjustment.final_rms_px, 1e-6);
  const std::vector<Camera> truth = InReferenceFrame(rig, 0);
  for (size_t c = 0; c < rig.size(); ++c) {
    EXPECT_LE((result.rig.cameras[c].Center() - truth[c].Center()).norm(), 1e-7);
    EXPECT_NEAR(result.rig.cameras[c].fx, rig[c].fx, 1e-4);
  }
  EXPECT_EQ(result.rig.cameras[0].R, Eigen::Matrix3d::Identity());
  EXPECT_EQ(result.rig.cameras[0].t, Eigen::Vector3d::Zero());
}

TEST(CalibrationOptions, ValidateNamesFieldValueAndRule) {
  auto message = [](const CalibrationOptions& o) {
    try {
      o.Validate();
    } catch (const OptionsError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CalibrationOptions o;
  EXPECT_EQ(message(o), "no error");
  o.min_views_per_camera = 2;
  EXPECT_EQ(message(o), "calibration.min_views_per_camera: 2; must be at least 3");
  o = {};
  o.max_intrinsics_views = 3;
  EXPECT_EQ(message(o),
            "calibration.max_intrinsics_views: 3; must be at least min_views_per_camera (4)");
  o = {};
  o.min_shared_frames = 0;
  EXPECT_EQ(message(o), "calibration.min_shared_frames: 0; must be at least 1");
  o = {};
  o.reference_camera = -2;
  EXPECT_EQ(message(o), "calibration.reference_camera: -2; must be a camera index >= 0");
  o = {};
  o.frame_rate_hz = 0;
  EXPECT_EQ(message(o), "calibration.frame_rate_hz: 0.000000 Hz; must be a finite value > 0");
  o = {};
  o.board.square_m = 0;
  EXPECT_EQ(message(o), "board.square_m: 0.000000 m; must be a finite length > 0");
  o = {};
  o.bundle_adjustment.loss_scale_px = -1;
  EXPECT_EQ(message(o),
            "bundle_adjustment.loss_scale_px: -1.000000 px; must be a finite value > 0");
}

TEST(FindCameraStreams, EmptyCameraFolderIsAnError) {
  const hair4d::testing::TempDir tmp;
  fs::create_directories(tmp / "cam0");
  try {
    FindCameraStreams(tmp.path(), {"cam0"});
    FAIL() << "no error";
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()),
              (tmp / "cam0").string() +
                  ": no frames for camera cam0: expected 000000.png, 000001.png, ...");
  }
  // Without --cameras an empty folder is not a stream, and then there are none.
  try {
    FindCameraStreams(tmp.path(), {});
    FAIL() << "no error";
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()),
              tmp.path().string() +
                  ": no camera streams: expected one sub-folder of %06d.png frames or one "
                  ".mp4/.avi video per camera");
  }
}

TEST(FindCameraStreams, MissingFolderOrCameraIsAnError) {
  const hair4d::testing::TempDir tmp;
  EXPECT_THROW(FindCameraStreams(tmp / "nowhere", {}), IoError);
  try {
    FindCameraStreams(tmp.path(), {"cam7"});
    FAIL() << "no error";
  } catch (const IoError& e) {
    EXPECT_EQ(e.subject(), (tmp / "cam7").string());
    EXPECT_NE(e.reason().find("no stream for camera cam7"), std::string::npos) << e.what();
  }
  EXPECT_THROW(FindCameraStreams(tmp.path(), {"cam0", "cam0"}), OptionsError);
}

TEST(DetectBoardInStream, FramesOfDifferentSizesAreAMismatch) {
  const hair4d::testing::TempDir tmp;
  fs::create_directories(tmp / "cam0");
  WriteImage(tmp / "cam0" / "000000.png", cv::Mat(48, 64, CV_8UC1, cv::Scalar(100)));
  WriteImage(tmp / "cam0" / "000001.png", cv::Mat(40, 64, CV_8UC1, cv::Scalar(100)));
  const std::vector<CameraStream> streams = FindCameraStreams(tmp.path(), {});
  ASSERT_EQ(streams.size(), 1u);
  try {
    DetectBoardInStream(streams[0], CalibrationBoard(), CornerDetectionOptions(), 1, 0, nullptr);
    FAIL() << "no error";
  } catch (const MismatchError& e) {
    EXPECT_EQ(std::string(e.what()), (tmp / "cam0" / "000001.png").string() +
                                         ": frame is 64x40, earlier frames are 64x48");
  }
}

TEST(DetectBoardInStream, StepAndMaxFramesPickEvenlySpacedFrames) {
  const hair4d::testing::TempDir tmp;
  fs::create_directories(tmp / "cam0");
  for (int f = 0; f < 7; ++f) {
    WriteImage(tmp / "cam0" / FrameFileName(f, ".png"), cv::Mat(48, 64, CV_8UC1, cv::Scalar(100)));
  }
  const std::vector<CameraStream> streams = FindCameraStreams(tmp.path(), {"cam0"});
  std::vector<int> seen;
  const CameraDetections d =
      DetectBoardInStream(streams[0], CalibrationBoard(), CornerDetectionOptions(), 3, 2,
                          [&](int done) { seen.push_back(done); });
  EXPECT_EQ(d.frames_read, 2);  // frames 0 and 3
  EXPECT_EQ(seen, (std::vector<int>{1, 2}));
  EXPECT_TRUE(d.corners_px.empty());
}

TEST(DetectBoardInStream, ReadsVideoStreams) {
  const hair4d::testing::TempDir tmp;
  const CalibrationBoard board;
  const Camera camera = MakeTestRig()[0];
  const std::vector<Eigen::Isometry3d> poses = MakeBoardPoses(board, 4, 6);
  {
    cv::VideoWriter writer((tmp / "cam0.avi").string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'),
                           25.0, cv::Size(camera.width, camera.height));
    ASSERT_TRUE(writer.isOpened());
    for (const Eigen::Isometry3d& pose : poses) {
      cv::Mat colour;
      cv::cvtColor(RenderBoard(camera, board, pose), colour, cv::COLOR_GRAY2BGR);
      writer.write(colour);
    }
  }
  const std::vector<CameraStream> streams = FindCameraStreams(tmp.path(), {});
  ASSERT_EQ(streams.size(), 1u);
  EXPECT_EQ(streams[0].camera, "cam0");
  EXPECT_TRUE(streams[0].is_video);
  const CameraDetections d =
      DetectBoardInStream(streams[0], board, CornerDetectionOptions(), 1, 0, nullptr);
  EXPECT_EQ(d.frames_read, 4);
  ASSERT_EQ(d.corners_px.size(), 4u);
  EXPECT_EQ(d.width, camera.width);
  // Compression moves corners a little; the order and position still hold.
  for (const auto& [frame, corners] : d.corners_px) {
    const std::vector<Eigen::Vector2d> truth = ProjectCorners(camera, board, poses[frame]);
    for (size_t i = 0; i < truth.size(); ++i) {
      EXPECT_LE((corners[i] - truth[i]).norm(), kMaxVideoCornerError_px) << frame << " " << i;
    }
  }
}

TEST(AverageRotations, IgnoresOutlyingSamples) {
  std::mt19937 rng(3);
  std::normal_distribution<double> normal(0.0, 1.0);
  const Eigen::Matrix3d truth =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  std::vector<Eigen::Matrix3d> samples;
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d axis(normal(rng), normal(rng), normal(rng));
    samples.push_back(truth * Eigen::AngleAxisd(0.002, axis.normalized()).toRotationMatrix());
  }
  samples.push_back(truth * Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()).toRotationMatrix());
  samples.push_back(truth * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()).toRotationMatrix());
  const RotationAverage average = AverageRotations(samples);
  EXPECT_LE(RotationAngleBetween(average.rotation, truth), 0.002);
  EXPECT_FALSE(average.inlier[20]);
  EXPECT_FALSE(average.inlier[21]);
  EXPECT_EQ(std::count(average.inlier.begin(), average.inlier.end(), true), 20);
}

}  // namespace
}  // namespace hair4d::calib
