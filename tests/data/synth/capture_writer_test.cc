#include "data/synth/capture_writer.h"

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "core/io/exr_map.h"
#include "core/io/image_io.h"
#include "core/io/rig_json.h"
#include "core/io/vtk_polydata.h"
#include "core/util/error.h"
#include "core/util/file_util.h"
#include "tests/support/temp_dir.h"

namespace hair4d::synth {
namespace {
namespace fs = std::filesystem;

constexpr int kFrames = 2;
constexpr double kMaxVtpPointError_m = 1e-6;  // float32 storage

SynthCaptureOptions SmallCapture(const fs::path& out) {
  SynthCaptureOptions o = SynthPresetOptions("wavy");
  o.out_dir = out;
  o.hair.strand_count = 400;
  o.frames = kFrames;
  o.width = 96;
  o.height = 72;
  o.render.threads = 2;
  return o;
}

std::string Bytes(const fs::path& p) { return ReadFile(p); }

TEST(SynthCapture, WritesTheCaptureLayout) {
  testing::TempDir dir;
  const SynthCaptureOptions o = SmallCapture(dir / "cap");
  const SynthCaptureSummary summary = WriteSynthCapture(o);
  EXPECT_EQ(summary.frames_rendered, kFrames);
  const fs::path out = o.out_dir;
  const Rig rig = ReadRigJson(out / "rig.json");
  ASSERT_EQ(rig.cameras.size(), 4u);
  for (int f = 0; f < kFrames; ++f) {
    for (const Camera& cam : rig.cameras) {
      const cv::Mat color = ReadColorImage(out / cam.name / FrameFileName(f, ".png"));
      EXPECT_EQ(color.cols, 96);
      const cv::Mat mask = ReadGrayImage(out / "masks" / cam.name / FrameFileName(f, ".png"));
      EXPECT_EQ(mask.rows, 72);
      const ExrImage depth =
          ReadExr(out / "groundtruth" / "depth" / cam.name / FrameFileName(f, ".exr"));
      EXPECT_EQ(depth.header.kind, "groundtruth_depth");
      EXPECT_EQ(depth.header.camera, cam.name);
      EXPECT_EQ(depth.header.frame, f);
      EXPECT_GT(depth.header.depth_min_m, 0.5);  // cameras are 0.75-0.95 m from the head
      EXPECT_LT(depth.header.depth_max_m, 1.3);
      EXPECT_LT(depth.header.depth_min_m, depth.header.depth_max_m);
      const cv::Mat& z = depth.Channel("Z", "depth");
      const cv::Mat& ids = depth.Channel("strand_id", "depth");
      const cv::Mat& hair = depth.Channel("hair", "depth");
      EXPECT_EQ(ids.type(), CV_32S);
      for (int y = 0; y < z.rows; ++y)
        for (int x = 0; x < z.cols; ++x) {
          if (hair.at<float>(y, x) == 1.0f) {
            ASSERT_GT(ids.at<int>(y, x), 0);
            ASSERT_EQ(mask.at<uchar>(y, x), 255);
            ASSERT_TRUE(std::isfinite(z.at<float>(y, x)));
          }
        }
      const ExrImage orient =
          ReadExr(out / "groundtruth" / "orientation" / cam.name / FrameFileName(f, ".exr"));
      EXPECT_TRUE(orient.HasChannel("orientation.re"));
      EXPECT_TRUE(orient.HasChannel("orientation.im"));
      EXPECT_TRUE(orient.HasChannel("confidence"));
    }
    const PolyData strands =
        ReadPolyData(out / "groundtruth" / "strands" / FrameFileName(f, ".vtp"));
    EXPECT_EQ(strands.lines.size(), 400u);
    ASSERT_NE(strands.FindArray("strand_id"), nullptr);
    ASSERT_NE(strands.FindArray("point_index"), nullptr);
    EXPECT_EQ(strands.FindArray("point_index")->values[1], 1.0);
  }
  const nlohmann::json scene = nlohmann::json::parse(ReadFile(out / "groundtruth" / "scene.json"));
  EXPECT_EQ(scene["seed"], 1);
  EXPECT_EQ(scene["hair"]["strand_count"], 400);
  EXPECT_EQ(scene["preset"], "wavy");
  EXPECT_TRUE(scene.contains("head_ellipsoid"));
  EXPECT_TRUE(scene.contains("head_motion"));
}

TEST(SynthCapture, StrandFileMatchesTheSimulation) {
  testing::TempDir dir;
  const SynthCaptureOptions o = SmallCapture(dir / "cap");
  WriteSynthCapture(o);
  const HairModel model = GenerateHair(o.hair);
  StrandSimulator sim(model, o.motion, o.dynamics, 100.0);
  const HairFrame frame = sim.Frame(1);
  const PolyData strands = ReadPolyData(o.out_dir / "groundtruth" / "strands" / "000001.vtp");
  ASSERT_EQ(strands.points.size(), frame.points.size());
  for (size_t k = 0; k < frame.points.size(); ++k)
    ASSERT_LT((strands.points[k] - frame.points[k]).norm(), kMaxVtpPointError_m);
}

// groundtruth/head/<frame>.json holds world_from_head and the angular velocity of
// HeadStateAt at the frame's time.
TEST(SynthCapture, HeadTruthMatchesTheHeadState) {
  constexpr double kPoseTolerance = 1e-12;
  testing::TempDir dir;
  SynthCaptureOptions o = SmallCapture(dir / "cap");
  o.motion = HeadMotionPresetOptions(HeadMotionPreset::kFast);
  WriteSynthCapture(o);
  for (int f = 0; f < kFrames; ++f) {
    const fs::path path = HeadTruthPath(o.out_dir, f);
    EXPECT_EQ(path, o.out_dir / "groundtruth" / "head" / FrameFileName(f, ".json"));
    const nlohmann::json j = nlohmann::json::parse(ReadFile(path));
    EXPECT_EQ(j["frame"], f);
    const double time_s = j["time_s"].get<double>();
    EXPECT_NEAR(time_s, f / 100.0, 1e-15);
    const HeadState s = HeadStateAt(o.motion, time_s);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(j["R"][r][c].get<double>(), s.world_from_head.linear()(r, c), kPoseTolerance);
      EXPECT_NEAR(j["t_m"][r].get<double>(), s.world_from_head.translation()(r), kPoseTolerance);
      EXPECT_NEAR(j["angular_velocity_rad_s"][r].get<double>(), s.angular_velocity(r),
                  kPoseTolerance);
    }
    if (f == 1) EXPECT_GT(s.angular_velocity.norm(), 1.0) << "the fast head turns";
  }
  // The strand file of the frame was posed by the same head: its roots moved rigidly.
  const HairModel model = GenerateHair(o.hair);
  const nlohmann::json j = nlohmann::json::parse(ReadFile(HeadTruthPath(o.out_dir, 1)));
  Eigen::Isometry3d world_from_head = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) world_from_head.linear()(r, c) = j["R"][r][c].get<double>();
    world_from_head.translation()(r) = j["t_m"][r].get<double>();
  }
  const PolyData strands = ReadPolyData(o.out_dir / "groundtruth" / "strands" / "000001.vtp");
  const int root = model.offsets[7];
  EXPECT_LT((strands.points[root] - world_from_head * model.rest_points[root]).norm(),
            kMaxVtpPointError_m);
}

// A capture written before the head truth existed gains it on a resume, without rendering.
TEST(SynthCapture, ResumeAddsMissingHeadTruthWithoutRendering) {
  testing::TempDir dir;
  const SynthCaptureOptions o = SmallCapture(dir / "cap");
  WriteSynthCapture(o);
  const std::string truth = Bytes(HeadTruthPath(o.out_dir, 1));
  fs::remove_all(o.out_dir / "groundtruth" / "head");
  const SynthCaptureSummary summary = WriteSynthCapture(o);
  EXPECT_EQ(summary.frames_rendered, 0);
  EXPECT_EQ(summary.frames_skipped, kFrames);
  EXPECT_EQ(Bytes(HeadTruthPath(o.out_dir, 1)), truth);
}

TEST(SynthCapture, SameSeedSameBytesAndResumeSkipsFinishedFrames) {
  testing::TempDir dir;
  const SynthCaptureOptions a = SmallCapture(dir / "a");
  SynthCaptureOptions b = SmallCapture(dir / "b");
  b.render.threads = 1;  // thread count does not matter
  WriteSynthCapture(a);
  WriteSynthCapture(b);
  for (const std::string rel :
       {"cam0/000001.png", "cam3/000000.png", "masks/cam2/000001.png",
        "groundtruth/strands/000001.vtp", "groundtruth/scene.json", "groundtruth/head/000001.json"})
    EXPECT_EQ(Bytes(a.out_dir / rel), Bytes(b.out_dir / rel)) << rel;

  // Remove one file of frame 1: a rerun renders only frame 1 and restores it.
  const fs::path removed = a.out_dir / "cam2" / "000001.png";
  const std::string before = Bytes(removed);
  fs::remove(removed);
  const SynthCaptureSummary summary = WriteSynthCapture(a);
  EXPECT_EQ(summary.frames_skipped, 1);
  EXPECT_EQ(summary.frames_rendered, 1);
  EXPECT_EQ(Bytes(removed), before);
}

TEST(SynthCapture, DifferentSeedDifferentImages) {
  testing::TempDir dir;
  const SynthCaptureOptions a = SmallCapture(dir / "a");
  SynthCaptureOptions b = SmallCapture(dir / "b");
  b.hair.seed = 2;
  WriteSynthCapture(a);
  WriteSynthCapture(b);
  EXPECT_NE(Bytes(a.out_dir / "cam0/000000.png"), Bytes(b.out_dir / "cam0/000000.png"));
}

TEST(SynthCapture, RefusesForeignOrDifferentFolders) {
  testing::TempDir dir;
  const fs::path foreign = dir / "foreign";
  fs::create_directories(foreign);
  std::ofstream(foreign / "notes.txt") << "mine";
  try {
    WriteSynthCapture(SmallCapture(foreign));
    FAIL() << "no error";
  } catch (const MismatchError& e) {
    EXPECT_EQ(e.subject(), foreign.string());
    EXPECT_NE(e.reason().find("refusing"), std::string::npos);
  }
  const SynthCaptureOptions o = SmallCapture(dir / "cap");
  WriteSynthCapture(o);
  SynthCaptureOptions other = o;
  other.hair.seed = 9;
  try {
    WriteSynthCapture(other);
    FAIL() << "no error";
  } catch (const MismatchError& e) {
    EXPECT_EQ(e.subject(), (o.out_dir / "groundtruth" / "scene.json").string());
  }
}

TEST(SynthCapture, CheckerboardWritesBoardGroundTruth) {
  testing::TempDir dir;
  SynthCaptureOptions o = SmallCapture(dir / "board");
  o.rig = RigPreset::kCheckerboard;
  o.width = 320;
  o.height = 240;
  WriteSynthCapture(o);
  const nlohmann::json board =
      nlohmann::json::parse(ReadFile(o.out_dir / "groundtruth" / "board" / "000001.json"));
  EXPECT_EQ(board["inner_corners"][0], 9);
  EXPECT_EQ(board["inner_corners"][1], 6);
  EXPECT_DOUBLE_EQ(board["square_size_m"].get<double>(), 0.025);
  ASSERT_EQ(board["corners_world"].size(), 54u);
  ASSERT_EQ(board["cameras"].size(), 4u);
  EXPECT_EQ(board["cameras"][0]["corners_px"].size(), 54u);
  EXPECT_TRUE(fs::exists(o.out_dir / "cam0" / "000001.png"));
  EXPECT_FALSE(fs::exists(o.out_dir / "masks"));
}

TEST(SynthCapture, WritesVideosInsteadOfPngFolders) {
  testing::TempDir dir;
  SynthCaptureOptions o = SmallCapture(dir / "video");
  o.video = VideoFormat::kAvi;
  o.width = 96;
  o.height = 80;  // MJPG wants multiples of 8 / 16
  WriteSynthCapture(o);
  EXPECT_GT(fs::file_size(o.out_dir / "cam0.avi"), 0u);
  EXPECT_FALSE(fs::exists(o.out_dir / "cam0"));
  EXPECT_TRUE(fs::exists(o.out_dir / "masks" / "cam0" / "000001.png"));
}

TEST(SynthCaptureOptions, ValidateNamesTheField) {
  SynthCaptureOptions o = SmallCapture("/tmp/unused");
  o.frames = 0;
  try {
    o.Validate();
    FAIL() << "no error";
  } catch (const OptionsError& e) {
    EXPECT_EQ(std::string(e.what()), "frames: 0 is outside [1, 100000]");
  }
  o = SmallCapture("");
  EXPECT_THROW(o.Validate(), OptionsError);
  try {
    SynthPresetOptions("afro");
    FAIL() << "no error";
  } catch (const OptionsError& e) {
    EXPECT_EQ(std::string(e.what()), "--preset: 'afro' is not one of demo, straight, wavy, curly");
  }
}

}  // namespace
}  // namespace hair4d::synth
