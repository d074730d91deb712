// ScoreReconstruction on a tiny hand-made scene with known answers: a plane of straight
// strands seen by two cameras side by side, a perfect depth map of cam0, a direction map
// 30° off the strands, and a fused cloud of cam0's true points (some 5 mm off).
#include "pipeline/scoring.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/eval/depth_eval.h"
#include "core/eval/error_image.h"
#include "core/io/exr_map.h"
#include "core/io/image_io.h"
#include "core/io/rig_json.h"
#include "core/io/vtk_polydata.h"
#include "core/mesh/oriented_points.h"
#include "core/util/error.h"
#include "core/util/file_util.h"
#include "tests/support/temp_dir.h"
#include "tests/support/thrown.h"

namespace hair4d {
namespace {
namespace fs = std::filesystem;
using testing::TempDir;
using testing::Thrown;

constexpr int kWidth = 40, kHeight = 30;
constexpr double kPlaneDepth_m = 0.8;
constexpr double kFocal_px = 2000.0;       // 1 px = 0.4 mm at the plane
constexpr double kStrandPitch_m = 0.3e-3;  // strands along x every 0.3 mm
constexpr int kOffsetPoints = 400;         // cloud points 5 mm off the plane
constexpr double kMaxAngleError_deg = 1e-3;

const double kCos30 = std::cos(M_PI / 6), kSin30 = std::sin(M_PI / 6);

class ScoreReconstructionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // cam1 sees the plane 5 cm to the right of cam0's view: no pixel in common.
    for (int c = 0; c < 2; ++c) {
      const Eigen::Vector3d eye(0.05 * c, 0, 0);
      rig_.cameras.push_back(LookAtCamera("cam" + std::to_string(c), kWidth, kHeight, kFocal_px,
                                          eye, eye + Eigen::Vector3d(0, 0, 1),
                                          Eigen::Vector3d(0, -1, 0)));
    }
    WriteRigJson(rig_, capture_ / "rig.json");
    PolyData strands;
    for (double y = -0.008; y <= 0.008; y += kStrandPitch_m) {
      const int first = static_cast<int>(strands.points.size());
      strands.points.emplace_back(-0.02, y, kPlaneDepth_m);
      strands.points.emplace_back(0.07, y, kPlaneDepth_m);
      strands.lines.push_back({first, first + 1});
    }
    for (int f = 0; f < 2; ++f) {
      WritePolyData(capture_ / "groundtruth" / "strands" / FrameFileName(f, ".vtp"), strands);
      for (const Camera& camera : rig_.cameras) {
        ExrImage truth;
        truth.header.kind = "groundtruth_depth";
        truth.channels = {{"Z", true_depth_}, {"hair", cv::Mat(kHeight, kWidth, CV_32F, 1.0)}};
        WriteExr(capture_ / "groundtruth" / "depth" / camera.name / FrameFileName(f, ".exr"),
                 truth);
      }
      DepthMapFile depth;
      depth.depth_m = true_depth_;
      WriteDepthMap(out_ / "depth" / "cam0" / FrameFileName(f, ".exr"), depth);
    }
  }

  // A direction map of cam0, frame 0: 30° from the strands in the x-z plane.
  void WriteDirection(cv::Size size = cv::Size(kWidth, kHeight), bool with_z = true) {
    ExrImage map;
    map.header.kind = "direction";
    map.channels = {{"direction.x", cv::Mat(size, CV_32F, kCos30)},
                    {"direction.y", cv::Mat(size, CV_32F, 0.0)}};
    if (with_z) map.channels.push_back({"direction.z", cv::Mat(size, CV_32F, kSin30)});
    WriteExr(DirectionPath(), map);
  }
  fs::path DirectionPath() const { return out_ / "direction" / "cam0" / "000000.exr"; }

  // The fused cloud of frame 0: cam0's true points, 30° off the strands, the first
  // kOffsetPoints of them also 5 mm further and 60° off.
  void WritePoints(int direction_components = 3) {
    OrientedPoints cloud;
    const std::vector<Eigen::Vector3f> truth = BackProjectDepth(rig_.cameras[0], true_depth_);
    for (size_t i = 0; i < truth.size() + kOffsetPoints; ++i) {
      const bool offset = i >= truth.size();
      const Eigen::Vector3f p = truth[offset ? i - truth.size() : i];
      cloud.positions.push_back(offset ? Eigen::Vector3f(p + Eigen::Vector3f(0, 0, 5e-3f)) : p);
      cloud.directions.push_back(offset ? Eigen::Vector3f(kSin30, 0, kCos30)
                                        : Eigen::Vector3f(kCos30, 0, kSin30));
      cloud.confidence.push_back(1.0f);
      cloud.view.push_back(0);
    }
    PolyData data = OrientedPointsToPolyData(cloud, 0, 0.0);
    for (PointArray& array : data.point_arrays) {
      if (array.name != "direction") continue;
      array.components = direction_components;
      array.values.resize(cloud.size() * direction_components);
    }
    WritePolyData(out_ / "points" / "000000.vtp", data);
  }

  EvalRequest Request() const {
    EvalRequest request;
    request.capture = capture_;
    request.out = out_;
    return request;
  }

  TempDir dir_;
  const fs::path capture_ = dir_ / "capture";
  const fs::path out_ = dir_ / "out";
  Rig rig_;
  const cv::Mat true_depth_{kHeight, kWidth, CV_32F, cv::Scalar(kPlaneDepth_m)};
};

TEST_F(ScoreReconstructionTest, ScoresDirectionMapAndFusedPointsWithKnownAnswers) {
  WriteDirection();
  WritePoints();
  const EvalResult result = ScoreReconstruction(Request());
  const nlohmann::json& report = result.report;

  const nlohmann::json& frames = report["references"]["cam0"]["frames"];
  ASSERT_EQ(frames.size(), 2u);
  const nlohmann::json& depth = frames[0]["reconstruction"];
  EXPECT_DOUBLE_EQ(depth["precision_2mm"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(depth["accuracy_within_2mm"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(depth["f_score_2mm"].get<double>(), 1.0);
  EXPECT_TRUE(frames[0]["smoothed_truth_5x5"].contains("f_score_2mm"));
  EXPECT_EQ(frames[0]["direction"]["points"].get<int>(), kWidth * kHeight);
  EXPECT_NEAR(frames[0]["direction"]["median_error_deg"].get<double>(), 30.0, kMaxAngleError_deg);
  EXPECT_NEAR(frames[0]["direction"]["p90_error_deg"].get<double>(), 30.0, kMaxAngleError_deg);
  EXPECT_FALSE(frames[1].contains("direction"));  // no direction map for frame 1
  const nlohmann::json& summary = report["references"]["cam0"]["summary"];
  EXPECT_NEAR(summary["direction"]["median_error_deg"].get<double>(), 30.0, kMaxAngleError_deg);
  EXPECT_DOUBLE_EQ(summary["reconstruction"]["f_score_2mm"].get<double>(), 1.0);

  // The cloud: 1,200 points on the strands and 400 points 5 mm off (precision 3/4);
  // the truth is cam0's 1,200 points, all on the cloud, and cam1's 1,200, all far
  // (completeness 1/2); F = 2·(3/4)·(1/2) / (5/4) = 0.6.
  ASSERT_TRUE(report.contains("fused_points"));
  const nlohmann::json& cloud_frames = report["fused_points"]["frames"];
  ASSERT_EQ(cloud_frames.size(), 1u);
  const nlohmann::json& cloud = cloud_frames[0];
  EXPECT_EQ(cloud["frame"].get<int>(), 0);
  EXPECT_EQ(cloud["points"].get<int>(), kWidth * kHeight + kOffsetPoints);
  EXPECT_EQ(cloud["truth_points"].get<int>(), 2 * kWidth * kHeight);
  EXPECT_DOUBLE_EQ(cloud["precision_2mm"].get<double>(), 0.75);
  EXPECT_DOUBLE_EQ(cloud["completeness_2mm"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(cloud["completeness_5mm"].get<double>(), 0.5);
  EXPECT_NEAR(cloud["f_score_2mm"].get<double>(), 0.6, 1e-12);
  EXPECT_LT(cloud["accuracy_median_mm"].get<double>(), 0.16);  // half the strand pitch
  EXPECT_NEAR(cloud["accuracy_p90_mm"].get<double>(), 5.0, 0.01);
  EXPECT_EQ(cloud["direction_points"].get<int>(), kWidth * kHeight + kOffsetPoints);
  EXPECT_NEAR(cloud["direction_error_median_deg"].get<double>(), 30.0, kMaxAngleError_deg);
  EXPECT_NEAR(cloud["direction_error_p90_deg"].get<double>(), 60.0, kMaxAngleError_deg);
  EXPECT_EQ(report["fused_points"]["summary"]["frames"].get<int>(), 1);
  EXPECT_NEAR(report["fused_points"]["summary"]["f_score_2mm"].get<double>(), 0.6, 1e-12);
  ASSERT_TRUE(report.contains("warnings"));
  EXPECT_NE(report["warnings"].dump().find("points: 1 frames have no fused points"),
            std::string::npos)
      << report["warnings"].dump();

  // Error images of the first frame only.
  ASSERT_EQ(result.images.size(), 2u);
  EXPECT_EQ(result.images[0].name, "depth_error");
  EXPECT_EQ(result.images[1].name, "direction_error");
  for (const EvalImage& image : result.images) {
    EXPECT_EQ(image.camera, "cam0");
    EXPECT_EQ(image.frame, 0);
    EXPECT_EQ(image.image.size(), cv::Size(kWidth + kErrorLegendWidth_px, kHeight));
  }
}

TEST_F(ScoreReconstructionTest, SkipsMissingDirectionAndPointFoldersSilently) {
  const EvalResult result = ScoreReconstruction(Request());
  EXPECT_FALSE(result.report.contains("fused_points"));
  EXPECT_FALSE(result.report.contains("warnings"));
  for (const auto& row : result.report["references"]["cam0"]["frames"]) {
    EXPECT_FALSE(row.contains("direction"));
  }
  EXPECT_FALSE(result.report["references"]["cam0"]["summary"].contains("direction"));
  ASSERT_EQ(result.images.size(), 1u);
  EXPECT_EQ(result.images[0].name, "depth_error");
}

TEST_F(ScoreReconstructionTest, WritesErrorImagesOfEveryFrameWhenAsked) {
  WriteDirection();
  EvalRequest request = Request();
  request.error_images_every_frame = true;
  const EvalResult result = ScoreReconstruction(request);
  ASSERT_EQ(result.images.size(), 3u);  // depth of frames 0 and 1, direction of frame 0
  const fs::path images = dir_ / "report" / "eval";
  WriteEvalImages(images, result.images);
  for (const EvalImage& image : result.images) {
    const fs::path path = EvalImagePath(images, image);
    EXPECT_EQ(path.parent_path(), images / "cam0");
    EXPECT_EQ(ReadColorImage(path).size(), image.image.size()) << path;
  }
  EXPECT_TRUE(fs::exists(images / "cam0" / "000001_depth_error.png"));
  EXPECT_TRUE(fs::exists(images / "cam0" / "000000_direction_error.png"));
}

TEST_F(ScoreReconstructionTest, DirectionMapOfAnotherSizeIsAMismatchNamingTheFile) {
  WriteDirection(cv::Size(kWidth / 2, kHeight / 2));
  const std::string message = Thrown<MismatchError>([&] { ScoreReconstruction(Request()); });
  EXPECT_NE(message.find(DirectionPath().string()), std::string::npos) << message;
  EXPECT_NE(message.find("20x15"), std::string::npos) << message;
}

TEST_F(ScoreReconstructionTest, DirectionMapWithoutAChannelIsAFormatErrorNamingIt) {
  WriteDirection(cv::Size(kWidth, kHeight), /*with_z=*/false);
  const std::string message = Thrown<FormatError>([&] { ScoreReconstruction(Request()); });
  EXPECT_NE(message.find(DirectionPath().string()), std::string::npos) << message;
  EXPECT_NE(message.find("direction.z"), std::string::npos) << message;
}

TEST_F(ScoreReconstructionTest, CloudDirectionsOfWrongWidthAreAFormatErrorNamingTheFile) {
  WritePoints(/*direction_components=*/1);
  const std::string message = Thrown<FormatError>([&] { ScoreReconstruction(Request()); });
  EXPECT_NE(message.find((out_ / "points" / "000000.vtp").string()), std::string::npos) << message;
  EXPECT_NE(message.find("'direction' has 1 components"), std::string::npos) << message;
}

}  // namespace
}  // namespace hair4d
