// The strand figures of ScoreReconstruction on a tiny hand-made scene with known answers:
// three straight strands 90 mm long, 4 mm apart, sliding 0.5 mm per frame in the plane two
// cameras see side by side; the reconstruction is the truth, 1 mm off it from frame 1 on.
#include <gtest/gtest.h>

#include <cmath>

#include "core/eval/depth_eval.h"  // kStrandSpacing_m
#include "core/eval/error_image.h"
#include "core/eval/strand_eval.h"
#include "core/eval/strand_image.h"
#include "core/io/exr_map.h"
#include "core/io/image_io.h"
#include "core/io/rig_json.h"
#include "core/io/vtk_polydata.h"
#include "core/strands/strand_set.h"
#include "core/util/error.h"
#include "core/util/file_util.h"
#include "pipeline/output_folder.h"
#include "pipeline/scoring.h"
#include "tests/support/temp_dir.h"
#include "tests/support/thrown.h"

namespace hair4d {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using testing::TempDir;
using testing::Thrown;

constexpr int kFrames = 4;
constexpr int kWidth = 40, kHeight = 30;
constexpr double kPlaneDepth_m = 0.8;
constexpr double kFocal_px = 2000.0;  // 1 px = 0.4 mm at the plane
constexpr int kStrands = 3;
constexpr int kPointsPerStrand = 91;     // x from −20 to 70 mm, 1 mm apart
constexpr double kStrandPitch_m = 4e-3;  // beyond twice the match distance
constexpr double kSpeed_m_per_frame = 0.5e-3;
constexpr double kOffset_m = 1e-3;      // the reconstruction's offset from frame 1 on
constexpr double kTolerance_mm = 1e-3;  // float32 points at 0.8 m
constexpr double kTolerance = 1e-6;

// Strand s, point j of frame t.
Eigen::Vector3d TruePoint(int s, int j, int t) {
  return {1e-3 * (j - 20), (s - 1) * kStrandPitch_m + kSpeed_m_per_frame * t, kPlaneDepth_m};
}

class StrandScoringTest : public ::testing::Test {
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
    const cv::Mat depth(kHeight, kWidth, CV_32F, cv::Scalar(kPlaneDepth_m));
    for (int f = 0; f < kFrames; ++f) {
      PolyData strands;
      for (int s = 0; s < kStrands; ++s) {
        std::vector<int> line;
        for (int j = 0; j < kPointsPerStrand; ++j) {
          line.push_back(static_cast<int>(strands.points.size()));
          strands.points.push_back(TruePoint(s, j, f));
        }
        strands.lines.push_back(line);
      }
      WritePolyData(capture_ / "groundtruth" / "strands" / FrameFileName(f, ".vtp"), strands);
      for (const Camera& camera : rig_.cameras) {
        ExrImage truth;
        truth.header.kind = "groundtruth_depth";
        truth.channels = {{"Z", depth}, {"hair", cv::Mat(kHeight, kWidth, CV_32F, 1.0)}};
        WriteExr(capture_ / "groundtruth" / "depth" / camera.name / FrameFileName(f, ".exr"),
                 truth);
        WriteImage(capture_ / camera.name / FrameFileName(f, ".png"),
                   cv::Mat(kHeight, kWidth, CV_8UC3, cv::Scalar(90, 120, 150)));
      }
      DepthMapFile recon;
      recon.depth_m = depth;
      WriteDepthMap(out_ / "depth" / "cam0" / FrameFileName(f, ".exr"), recon);
    }
  }

  // Frame f's reconstruction: the truth, kOffset_m further from the cameras from frame 1
  // on; strand 2 inactive in the last frame.
  StrandSet Reconstruction(int f) const {
    StrandSet set;
    set.frame = f;
    set.time_s = f / rig_.frame_rate_hz;
    set.next_id = kStrands;
    for (int s = 0; s < kStrands; ++s) {
      Strand strand;
      strand.id = s;
      strand.active = !(s == 2 && f == kFrames - 1);
      for (int j = 0; j < kPointsPerStrand; ++j) {
        const Eigen::Vector3d offset(0, 0, f > 0 ? kOffset_m : 0.0);
        strand.points.push_back((TruePoint(s, j, f) + offset).cast<float>());
        strand.confidence.push_back(1.0f);
        strand.velocity.push_back(Eigen::Vector3f::Zero());
      }
      strand.directions = PolylineTangents(strand.points);
      set.strands.push_back(strand);
    }
    return set;
  }

  void WriteStrands(const std::function<StrandSet(int)>& make, int frames = kFrames) const {
    const OutputFolder folder(out_, rig_);
    for (int f = 0; f < frames; ++f) folder.WriteStrands(make(f));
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
};

double Figure(const json& block, const std::string& key) {
  EXPECT_TRUE(block.contains(key) && block[key].is_number()) << key << " in " << block.dump();
  return block.value(key, NAN);
}

TEST_F(StrandScoringTest, ScoresPrecisionRecallDisplacementAndJitterWithKnownAnswers) {
  WriteStrands([&](int f) { return Reconstruction(f); });
  const EvalResult result = ScoreReconstruction(Request());
  ASSERT_TRUE(result.report.contains("strands"));
  const json& frames = result.report["strands"]["frames"];
  ASSERT_EQ(frames.size(), static_cast<size_t>(kFrames));
  // Each camera's pixel centres (0.4 mm apart) span 15.6 mm of x; a strand, 0.1 or 0.2 mm
  // from the nearest row of them, is visible within a footprint of them: 15.6 mm and at each
  // end 0.35 ± 0.04 mm more (√(0.4² − 0.2²) = 0.346, √(0.4² − 0.1²) = 0.387), up to a
  // piece's length, in each of the two views, of each 90 mm strand.
  const double visible_share = 2 * (15.6 + 2 * 0.35) / 90.0;
  const double visible_share_tolerance = 2 * 2 * (kStrandSpacing_m * 1e3 + 0.04) / 90.0;
  for (int f = 0; f < kFrames; ++f) {
    const json& row = frames[f];
    SCOPED_TRACE("frame " + std::to_string(f));
    EXPECT_EQ(row["frame"].get<int>(), f);
    EXPECT_EQ(row["strands"].get<int>(), kStrands);
    EXPECT_EQ(row["active_strands"].get<int>(), f == kFrames - 1 ? 2 : 3);
    EXPECT_EQ(row["new_strands"].get<int>(), f == 0 ? kStrands : 0);
    EXPECT_EQ(row["point_count_changes"].get<int>(), 0);
    EXPECT_EQ(row["dropped_ids"].get<int>(), 0);
    EXPECT_NEAR(Figure(row, "length_median_mm"), 90.0, kTolerance_mm);
    EXPECT_NEAR(Figure(row, "truth_length_mm"), kStrands * 90.0, kTolerance_mm);
    EXPECT_NEAR(Figure(row, "truth_visible_share"), visible_share, visible_share_tolerance);
    // 1 mm off the truth is within the 2 mm.
    EXPECT_NEAR(Figure(row, "precision_2mm_20deg"), 1.0, kTolerance);
    // The last frame misses strand 2: a third of the visible length.
    EXPECT_NEAR(Figure(row, "recall_2mm_20deg"), f == kFrames - 1 ? 2.0 / 3.0 : 1.0, kTolerance);
    if (f == 0) {
      EXPECT_EQ(row["displacement_points"].get<int>(), 0);
      EXPECT_FALSE(row.contains("displacement_error_median_mm"));
      continue;
    }
    const int followed = f == kFrames - 1 ? 2 : 3;
    EXPECT_EQ(row["displacement_points"].get<int>(), followed * kPointsPerStrand);
    EXPECT_NEAR(Figure(row, "displacement_error_median_mm"), kOffset_m * 1e3, kTolerance_mm);
    EXPECT_NEAR(Figure(row, "displacement_error_p90_mm"), kOffset_m * 1e3, kTolerance_mm);
    EXPECT_NEAR(Figure(row, "true_motion_median_mm"), kSpeed_m_per_frame * f * 1e3, kTolerance_mm);
  }
  const json& summary = result.report["strands"]["summary"];
  EXPECT_EQ(summary["frames"].get<int>(), kFrames);
  EXPECT_EQ(summary["empty_frames"].get<int>(), 0);
  EXPECT_EQ(summary["strand_ids"].get<int>(), kStrands);
  EXPECT_EQ(summary["new_strands"].get<int>(), kStrands);
  EXPECT_TRUE(summary["ids_constant"].get<bool>());
  EXPECT_EQ(summary["last_frame"].get<int>(), kFrames - 1);
  EXPECT_NEAR(Figure(summary, "displacement_error_last_median_mm"), 1.0, kTolerance_mm);
  EXPECT_NEAR(Figure(summary, "displacement_error_last_p90_mm"), 1.0, kTolerance_mm);
  EXPECT_NEAR(Figure(summary, "recall_2mm_20deg"), (3 + 2.0 / 3.0) / kFrames, kTolerance);
  // Second differences: frames 0-2, all three strands, |−offset| = 1 mm; frames 1-3, strands
  // 0 and 1, 0 (the truth moves evenly): (3 · 1 + 2 · 0) / 5 mm.
  EXPECT_NEAR(Figure(summary, "jitter_mm"), 3.0 / 5.0, kTolerance_mm);
  EXPECT_NEAR(Figure(summary, "jitter_truth_mm"), 0.0, kTolerance_mm);
  EXPECT_EQ(Figure(summary, "match_distance_mm"), kStrandMatchDistance_m * 1e3);
  EXPECT_EQ(Figure(summary, "match_angle_deg"), kStrandMatchAngle_deg);
  EXPECT_FALSE(result.report.contains("warnings")) << result.report["warnings"].dump();

  // Pictures of the first and the last frame, one per camera, beside the depth error image.
  std::vector<std::pair<std::string, int>> pictures;
  for (const EvalImage& image : result.images) {
    if (image.name != "strands") continue;
    pictures.emplace_back(image.camera, image.frame);
    EXPECT_EQ(image.image.size(), cv::Size(kWidth, kHeight));
  }
  const std::vector<std::pair<std::string, int>> expected = {
      {"cam0", 0}, {"cam1", 0}, {"cam0", kFrames - 1}, {"cam1", kFrames - 1}};
  EXPECT_EQ(pictures, expected);
  EXPECT_EQ(result.images.size(), expected.size() + 1);  // and cam0's depth error
}

TEST_F(StrandScoringTest, WritesStrandPicturesOfEveryFrameWhenAsked) {
  WriteStrands([&](int f) { return Reconstruction(f); });
  EvalRequest request = Request();
  request.error_images_every_frame = true;
  const EvalResult result = ScoreReconstruction(request);
  const fs::path images = dir_ / "report" / "eval";
  WriteEvalImages(images, result.images);
  const cv::Vec3b dimmed =
      ReadColorImage(capture_ / "cam0" / "000000.png").at<cv::Vec3b>(0, 0) * kStrandImageBackground;
  for (int f = 0; f < kFrames; ++f) {
    for (const Camera& camera : rig_.cameras) {
      const fs::path path = images / camera.name / (FrameFileName(f, "") + "_strands.png");
      ASSERT_TRUE(fs::exists(path)) << path;
      const cv::Mat picture = ReadColorImage(path);
      EXPECT_EQ(picture.size(), cv::Size(kWidth, kHeight));
      // The strands cross each view: some pixels are not the dimmed input.
      int drawn = 0;
      for (auto it = picture.begin<cv::Vec3b>(); it != picture.end<cv::Vec3b>(); ++it) {
        drawn += cv::norm(*it, dimmed, cv::NORM_INF) > 2 ? 1 : 0;
      }
      EXPECT_GT(drawn, kWidth) << path;
    }
  }
}

TEST_F(StrandScoringTest, EmptyStrandSetsAreValidFramesCountedAsEmpty) {
  WriteStrands([&](int f) {
    StrandSet set;
    set.frame = f;
    set.time_s = f / rig_.frame_rate_hz;
    return set;
  });
  const EvalResult result = ScoreReconstruction(Request());
  const json& strands = result.report["strands"];
  ASSERT_EQ(strands["frames"].size(), static_cast<size_t>(kFrames));
  for (const json& row : strands["frames"]) {
    EXPECT_EQ(row["active_strands"].get<int>(), 0);
    EXPECT_TRUE(row["precision_2mm_20deg"].is_null());
    EXPECT_TRUE(row["length_median_mm"].is_null());
    EXPECT_EQ(row["recall_2mm_20deg"].get<double>(), 0.0);
  }
  EXPECT_EQ(strands["summary"]["empty_frames"].get<int>(), kFrames);
  EXPECT_TRUE(strands["summary"]["jitter_mm"].is_null());
  EXPECT_TRUE(strands["summary"]["ids_constant"].get<bool>());
}

TEST_F(StrandScoringTest, FramesWithoutAStrandFileAreAWarningAndIdsThatVanishAreCounted) {
  // Frames 0-2 only, and strand 1 gone from frame 2's file.
  WriteStrands(
      [&](int f) {
        StrandSet set = Reconstruction(f);
        if (f == 2) set.strands.erase(set.strands.begin() + 1);
        return set;
      },
      kFrames - 1);
  const EvalResult result = ScoreReconstruction(Request());
  const json& summary = result.report["strands"]["summary"];
  EXPECT_EQ(summary["frames"].get<int>(), kFrames - 1);
  EXPECT_EQ(summary["dropped_ids"].get<int>(), 1);
  EXPECT_FALSE(summary["ids_constant"].get<bool>());
  EXPECT_NE(result.report["warnings"].dump().find("strands: 1 frames have no strand file"),
            std::string::npos)
      << result.report["warnings"].dump();
}

TEST_F(StrandScoringTest, WithoutStrandsOrWithTheirScoringOffTheReportIsAsBefore) {
  const EvalResult before = ScoreReconstruction(Request());
  EXPECT_FALSE(before.report.contains("strands"));
  WriteStrands([&](int f) { return Reconstruction(f); });
  EvalRequest request = Request();
  request.score_strands = false;
  const EvalResult off = ScoreReconstruction(request);
  EXPECT_EQ(off.report, before.report);
  ASSERT_EQ(off.images.size(), before.images.size());
  for (const EvalImage& image : off.images) EXPECT_NE(image.name, "strands");
}

TEST_F(StrandScoringTest, ACorruptStrandFileIsAnErrorNamingIt) {
  WriteStrands([&](int f) { return Reconstruction(f); });
  const fs::path path = out_ / "strands" / "strands_000001.vtp";
  WriteFileAtomically(path, "not a vtp file");
  const std::string message = Thrown<FormatError>([&] { ScoreReconstruction(Request()); });
  EXPECT_NE(message.find(path.string()), std::string::npos) << message;
}

}  // namespace
}  // namespace hair4d
