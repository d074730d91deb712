// Guards the pipeline's figures (issue 17, item 5): `hair4d synth` renders a
// small capture, `hair4d run` reconstructs and tracks it with the default
// options, `hair4d eval` scores it, and the scores must stay within limits
// 1.5-2x the measured figures (2/3 for shares). A change that makes depth or
// tracking clearly worse fails here; pipeline_test.cc checks only that the
// outputs exist and have the documented shape.
//
// The figures, the spread over seeds, the limits and the deliberate breaks
// that cross them: docs/notes/2026-12-19-figure-guard.md. The pipeline is
// deterministic for a given capture, so the same build gives the same figures.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

#include "core/util/file_util.h"
#include "tests/support/temp_dir.h"

namespace hair4d {
namespace {

namespace fs = std::filesystem;
using testing::CommandResult;
using testing::RunCommand;

// 320x240, 3,000 strands, 8 frames of the demo hairstyle, front rig, seed 1:
// 25-65 s for synth + run + eval on 2 busy cores.
constexpr int kFrames = 8;
const char* const kSynthArgs =
    " --preset demo --width 320 --height 240 --strands 3000 --seed 1 --quiet";

// Measured on this capture (cam0, mean over the 8 frames; seeds 2 and 3 in
// brackets): accuracy median 1.76 mm (1.74, 1.76), p90 10.4 mm (16.2, 20.3),
// completeness within 2 / 5 mm 13.5% / 39.0% (13.7 / 37.8, 13.6 / 39.6).
// These move by <= 2% between seeds and not at all between runs or thread
// counts, so the limits sit at 1.5x (2/3 for shares): depth labels one step
// off take completeness within 2 mm to 6.2%.
constexpr double kMaxAccuracyMedian_mm = 2.6;
// The p90 moves by 2x between seeds, so its limit is 2.4x seed 1's and 1.2x the
// worst seed's (the orientation data term alone reaches 58 mm).
constexpr double kMaxAccuracyP90_mm = 25.0;
constexpr double kMinCompleteness2mm = 0.09;
constexpr double kMinCompleteness5mm = 0.26;
// Precision (share of points within 2 mm of a strand) 55.1% (55.1, 54.4) and the F-score
// at 2 mm 21.7% (22.0, 21.8), limits at 2/3; the oriented points' F (over the four views'
// true hair) 18.7% (19.5, 19.2).
constexpr double kMinPrecision2mm = 0.37;
constexpr double kMinFScore2mm = 0.145;
constexpr double kMinPointsFScore2mm = 0.125;
// 3D direction error median 16.7° (17.1, 16.4). Its limit is 1.25x the worst seed's: the
// directions solved from the matching fields instead of the averaged ones score 23.4°.
constexpr double kMaxDirectionErrorMedian_deg = 21.0;
// Tracked sequence, after 7 frames (true motion median 7.3 mm): displacement
// error median 1.59 mm (1.68, 2.03; 2x for its limit, as it moves by 1.3x
// between seeds); tracked mesh accuracy median 1.75 mm (1.71, 1.84; 1.5x). With the
// own-envelope test of the outer layer (2026-12-25): 1.43 mm (1.64, 1.79) and 1.80 mm
// (1.73, 1.91).
constexpr double kMaxDisplacementErrorMedian_mm = 3.2;
constexpr double kMaxMeshAccuracyMedian_mm = 2.6;
// Its coverage (share of cam0's true hair within 5 mm of a tracked vertex) 36.2 % (36.2,
// 36.1), limit at 2/3: meshing only the pixels no other view hides by 1 mm keeps 18.8 % and
// passes the accuracy and displacement limits (2.11 mm, 1.65 mm).
constexpr double kMinMeshCoverage5mm = 0.24;

// Strands (issue 19), traced with a 4 mm support radius (the default 2 mm is for 640×480;
// at 320×240 the points are half as dense): precision 45.1 %, recall 4.1 % of the visible
// true length, median length 11.7 mm, displacement error after 7 frames 2.25 mm, ids
// constant. Limits at 2/3 (shares, length) and 2x (displacement); no linking and no length
// floor score precision 41.4 % but median length 3.3 mm (docs/notes/2026-12-20-strands.md).
const char* const kStrandArgs = " --strand-support-radius-m 0.004";
constexpr double kMinStrandPrecision = 0.30;
constexpr double kMinStrandRecall = 0.027;
constexpr double kMinStrandLengthMedian_mm = 7.9;
constexpr double kMaxStrandDisplacement_mm = 4.7;

// Head pose (issue 20) over the same 8 frames (the run's head stage): rotation error median
// 1.05° (1.00, 1.56), position 1.66 mm (0.85, 2.17), limits 1.5x the worst seed. They catch
// a lost head (27° on the fast preset), not the sphere as the origin here (1.61°, 2.63 mm),
// which seed 3's spread would hide; the back rig has its own capture (the second test).
constexpr double kMaxHeadRotationMedian_deg = 2.4;
constexpr double kMaxHeadPositionMedian_mm = 3.3;
// Back rig: 16 frames of the curly hairstyle at 320×240, `hair4d reconstruct`, `hair4d head`:
// rotation error median 0.57° (seed 2: 0.87°), position 0.86 mm (1.01 mm). With the centroid
// as the head frame's origin, which the auto rule replaces by the sphere there, 2.47° and
// 4.64 mm (8.67°, 16.7 mm): docs/notes/2026-12-25-head-centre.md. Limits 1.7x and 2.5x the
// worse seed.
constexpr int kBackHeadFrames = 16;
constexpr double kMaxBackHeadRotationMedian_deg = 1.5;
constexpr double kMaxBackHeadPositionMedian_mm = 2.5;

using testing::Hair4d;

// `object[key]` as a number; a missing or null figure (eval writes null for
// NaN) is a failure, and then NaN fails every comparison below too.
double Figure(const nlohmann::json& object, const std::string& key) {
  if (!object.contains(key) || !object[key].is_number()) {
    ADD_FAILURE() << "eval.json has no number '" << key << "' in " << object.dump();
    return std::numeric_limits<double>::quiet_NaN();
  }
  return object[key].get<double>();
}

TEST(Figures, DefaultPipelineOnASmallCaptureStaysWithinTheLimits) {
  const testing::TempDir dir;
  const fs::path capture = dir.path() / "capture";
  const fs::path out = dir.path() / "recon";
  CommandResult r = RunCommand(Hair4d("synth --out " + capture.string() + " --frames " +
                                      std::to_string(kFrames) + kSynthArgs));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = RunCommand(
      Hair4d("run --quiet --capture " + capture.string() + " --out " + out.string() + kStrandArgs));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = RunCommand(Hair4d("eval --quiet --capture " + capture.string() + " --out " + out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;

  const nlohmann::json eval = nlohmann::json::parse(ReadFile(out / "eval.json"));
  ASSERT_TRUE(eval.contains("references") && eval["references"].contains("cam0")) << eval.dump();
  const nlohmann::json& depth = eval["references"]["cam0"]["summary"]["reconstruction"];
  EXPECT_LT(Figure(depth, "accuracy_median_mm"), kMaxAccuracyMedian_mm);
  EXPECT_LT(Figure(depth, "accuracy_p90_mm"), kMaxAccuracyP90_mm);
  EXPECT_GT(Figure(depth, "completeness_2mm"), kMinCompleteness2mm);
  EXPECT_GT(Figure(depth, "completeness_5mm"), kMinCompleteness5mm);
  EXPECT_GT(Figure(depth, "precision_2mm"), kMinPrecision2mm);
  EXPECT_GT(Figure(depth, "f_score_2mm"), kMinFScore2mm);
  ASSERT_TRUE(eval["references"]["cam0"]["summary"].contains("direction")) << eval.dump();
  EXPECT_LT(Figure(eval["references"]["cam0"]["summary"]["direction"], "median_error_deg"),
            kMaxDirectionErrorMedian_deg);
  ASSERT_TRUE(eval.contains("fused_points")) << eval.dump();
  EXPECT_GT(Figure(eval["fused_points"]["summary"], "f_score_2mm"), kMinPointsFScore2mm);

  ASSERT_TRUE(eval.contains("sequence") && eval["sequence"].is_object()) << eval.dump();
  const nlohmann::json& sequence = eval["sequence"];
  ASSERT_TRUE(sequence["topology_constant"].is_boolean()) << sequence.dump();
  EXPECT_TRUE(sequence["topology_constant"].get<bool>());
  // The displacement is measured over the first segment: it must be the whole
  // sequence, or a tracker that re-templates every frame scores 0 mm.
  EXPECT_EQ(Figure(sequence, "first_segment_frames"), kFrames);
  EXPECT_LT(Figure(sequence, "displacement_error_median_mm"), kMaxDisplacementErrorMedian_mm);
  EXPECT_LT(Figure(sequence, "mesh_accuracy_median_mm"), kMaxMeshAccuracyMedian_mm);
  EXPECT_GT(Figure(sequence, "mesh_coverage_5mm"), kMinMeshCoverage5mm);
  ASSERT_TRUE(eval.contains("strands") && eval["strands"].contains("summary")) << eval.dump();
  const nlohmann::json& strands = eval["strands"]["summary"];
  EXPECT_GT(Figure(strands, "precision_2mm_20deg"), kMinStrandPrecision);
  EXPECT_GT(Figure(strands, "recall_2mm_20deg"), kMinStrandRecall);
  EXPECT_GT(Figure(strands, "length_median_mm"), kMinStrandLengthMedian_mm);
  EXPECT_LT(Figure(strands, "displacement_error_last_median_mm"), kMaxStrandDisplacement_mm);
  ASSERT_TRUE(strands["ids_constant"].is_boolean());
  EXPECT_TRUE(strands["ids_constant"].get<bool>());
  ASSERT_TRUE(eval.contains("head_pose") && eval["head_pose"].contains("summary")) << eval.dump();
  const nlohmann::json& head = eval["head_pose"]["summary"];
  EXPECT_LT(Figure(head, "rotation_error_median_deg"), kMaxHeadRotationMedian_deg);
  EXPECT_LT(Figure(head, "position_error_median_mm"), kMaxHeadPositionMedian_mm);
  // eval's table, so that a failure shows every figure at once.
  if (HasFailure()) std::printf("hair4d eval:\n%s", r.output.c_str());
}

TEST(Figures, TheHeadPoseOnTheBackRigStaysWithinTheLimits) {
  const testing::TempDir dir;
  const fs::path capture = dir.path() / "capture";
  const fs::path out = dir.path() / "recon";
  CommandResult r = RunCommand(Hair4d("synth --out " + capture.string() + " --frames " +
                                      std::to_string(kBackHeadFrames) +
                                      " --preset curly --rig back --width 320 --height 240 "
                                      "--strands 3000 --seed 1 --quiet"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = RunCommand(
      Hair4d("reconstruct --quiet --capture " + capture.string() + " --out " + out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = RunCommand(Hair4d("head --quiet --out " + out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // The head pose alone: a folder with only head/ (no depth maps to score).
  const fs::path poses = dir.path() / "poses";
  fs::create_directories(poses / "head");
  fs::copy_file(out / "head" / "head_pose.json", poses / "head" / "head_pose.json");
  r = RunCommand(Hair4d("eval --quiet --capture " + capture.string() + " --out " + poses.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json eval = nlohmann::json::parse(ReadFile(poses / "eval.json"));
  ASSERT_TRUE(eval.contains("head_pose") && eval["head_pose"].contains("summary")) << eval.dump();
  const nlohmann::json& head = eval["head_pose"]["summary"];
  EXPECT_EQ(Figure(head, "frames_with_pose"), kBackHeadFrames);
  EXPECT_LT(Figure(head, "rotation_error_median_deg"), kMaxBackHeadRotationMedian_deg);
  EXPECT_LT(Figure(head, "position_error_median_mm"), kMaxBackHeadPositionMedian_mm);
  if (HasFailure()) std::printf("hair4d eval:\n%s", r.output.c_str());
}

}  // namespace
}  // namespace hair4d
