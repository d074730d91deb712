// `hair4d eval` of a head pose track on a tiny synthetic capture with the fast head motion:
// a hand-written OUT/head/head_pose.json holds the true poses in another head frame (a
// fixed change of frame), no pose for one frame and a known extra rotation for another, so
// every figure has a known answer; --frames is respected; bad files are refused by name.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/util/file_util.h"
#include "tests/support/temp_dir.h"

namespace hair4d {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::CommandResult;
using testing::Hair4d;
using testing::RunCommand;

constexpr int kFrames = 5;
constexpr int kNoPoseFrame = 2;
constexpr int kTurnedFrame = 4;
constexpr double kExtraRotation_deg = 2.0;
constexpr double kTolerance_deg = 1e-6;
constexpr double kTolerance_mm = 1e-6;

Eigen::Isometry3d ReadTruth(const fs::path& capture, int f) {
  const json j =
      json::parse(ReadFile(capture / "groundtruth" / "head" / FrameFileName(f, ".json")));
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) pose.linear()(r, c) = j["R"][r][c].get<double>();
    pose.translation()(r) = j["t_m"][r].get<double>();
  }
  return pose;
}

json PoseJson(const Eigen::Isometry3d& p) {
  json r = json::array();
  for (int row = 0; row < 3; ++row)
    r.push_back({p.linear()(row, 0), p.linear()(row, 1), p.linear()(row, 2)});
  return {{"R", r}, {"t_m", {p.translation().x(), p.translation().y(), p.translation().z()}}};
}

class EvalHeadPose : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir();
    capture_ = dir_->path() / "capture";
    out_ = dir_->path() / "out";
    const CommandResult r = RunCommand(
        Hair4d("synth --out " + capture_.string() + " --frames " + std::to_string(kFrames) +
               " --strands 200 --width 64 --height 48 --head-motion fast --quiet"));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    // The tracker's head frame: turned and shifted against the synthetic head's.
    Eigen::Isometry3d frame_change = Eigen::Isometry3d::Identity();
    frame_change.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 1, 0).normalized()).matrix();
    frame_change.translation() = Eigen::Vector3d(0.01, 0.05, -0.02);
    json frames = json::array();
    for (int f = 0; f < kFrames; ++f) {
      Eigen::Isometry3d estimate = ReadTruth(capture_, f) * frame_change;
      if (f == kTurnedFrame) {
        // 2 degrees more about the true head centre.
        const Eigen::Vector3d c = ReadTruth(capture_, f).translation();
        const Eigen::Isometry3d turn =
            Eigen::Translation3d(c) *
            Eigen::AngleAxisd(kExtraRotation_deg * M_PI / 180.0, Eigen::Vector3d::UnitY()) *
            Eigen::Translation3d(-c);
        estimate = turn * estimate;
      }
      frames.push_back({{"frame", f},
                        {"time_s", f / 100.0},
                        {"pose", f == kNoPoseFrame ? json() : PoseJson(estimate)},
                        {"ess", 0.6},
                        {"confidence", 0.9},
                        {"views_used", 4},
                        {"views_empty", 0}});
    }
    const json file = {{"format", "hair4d_head_pose"},
                       {"version", 1},
                       {"frame_rate_hz", 100},
                       {"proxy", json::object()},
                       {"frames", frames}};
    fs::create_directories(out_ / "head");
    WriteFileAtomically(out_ / "head" / "head_pose.json", file.dump(1));
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }

  static CommandResult Eval(const fs::path& out, const std::string& options,
                            const fs::path& report) {
    return RunCommand(Hair4d("eval --quiet --capture " + capture_.string() + " --out " +
                             out.string() + " --json " + report.string() + options));
  }

  static testing::TempDir* dir_;
  static fs::path capture_, out_;
};
testing::TempDir* EvalHeadPose::dir_ = nullptr;
fs::path EvalHeadPose::capture_, EvalHeadPose::out_;

TEST_F(EvalHeadPose, KnownFrameChangeAndExtraRotationGiveKnownErrors) {
  const fs::path report = dir_->path() / "eval.json";
  const CommandResult r = Eval(out_, "", report);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("head pose, 5 frames (4 with a pose, 1 without)"), std::string::npos)
      << r.output;
  const json head = json::parse(ReadFile(report))["head_pose"];
  const json& s = head["summary"];
  EXPECT_EQ(s["frames"], kFrames);
  EXPECT_EQ(s["frames_with_pose"], kFrames - 1);
  EXPECT_EQ(s["frames_without_pose"], 1);
  EXPECT_EQ(s["frames_not_in_file"], 0);
  EXPECT_EQ(s["reference_frame"], 0);
  EXPECT_NEAR(s["rotation_error_max_deg"].get<double>(), kExtraRotation_deg, kTolerance_deg);
  EXPECT_NEAR(s["rotation_error_median_deg"].get<double>(), 0.0, kTolerance_deg);
  EXPECT_NEAR(s["position_error_max_mm"].get<double>(), 0.0, kTolerance_mm);
  EXPECT_GT(s["true_rotation_median_deg"].get<double>(), 1.0) << "the fast head turns";
  ASSERT_EQ(head["frames"].size(), static_cast<size_t>(kFrames - 1));
  for (const json& row : head["frames"]) {
    EXPECT_NE(row["frame"], kNoPoseFrame);
    EXPECT_NEAR(row["rotation_error_deg"].get<double>(),
                row["frame"] == kTurnedFrame ? kExtraRotation_deg : 0.0, kTolerance_deg);
  }
}

TEST_F(EvalHeadPose, FramesOptionLimitsTheScoredFrames) {
  const fs::path report = dir_->path() / "eval_part.json";
  const CommandResult r = Eval(out_, " --frames 1:4", report);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json eval = json::parse(ReadFile(report));
  const json& s = eval["head_pose"]["summary"];
  EXPECT_EQ(s["frames"], 3);
  EXPECT_EQ(s["frames_with_pose"], 2);
  EXPECT_EQ(s["reference_frame"], 1);
  EXPECT_NEAR(s["rotation_error_max_deg"].get<double>(), 0.0, kTolerance_deg);
}

TEST_F(EvalHeadPose, BadFilesAreRefusedByName) {
  const fs::path bad = dir_->path() / "bad";
  fs::create_directories(bad / "head");
  const fs::path file = bad / "head" / "head_pose.json";
  const fs::path report = dir_->path() / "eval_bad.json";
  WriteFileAtomically(file, "{\"format\": \"hair4d_head_pose\", \"frames\": [");
  testing::ExpectError(Eval(bad, "", report), file.string() + ": not valid JSON");
  WriteFileAtomically(file, "{\"format\": \"hair4d_tracks\", \"version\": 1, \"frames\": []}");
  testing::ExpectError(Eval(bad, "", report),
                       file.string() + ": \"format\" is not \"hair4d_head_pose\"");
  WriteFileAtomically(file,
                      "{\"format\": \"hair4d_head_pose\", \"version\": 1, \"frames\": "
                      "[{\"frame\": 0, \"pose\": {\"R\": [[2,0,0],[0,1,0],[0,0,1]], "
                      "\"t_m\": [0,0,0]}}]}");
  testing::ExpectError(Eval(bad, "", report),
                       file.string() + ": frames[0] (frame 0): \"R\" is not a rotation");
  WriteFileAtomically(file,
                      "{\"format\": \"hair4d_head_pose\", \"version\": 1, \"frames\": "
                      "[{\"frame\": 0, \"pose\": {\"R\": [[1,0,0],[0,1,0]], \"t_m\": [0,0,0]}}]}");
  testing::ExpectError(Eval(bad, "", report),
                       file.string() + ": frames[0] (frame 0): \"R\" must be 3 rows of 3 numbers");
}

// A capture made before the head truth existed: the message says how to add it.
TEST_F(EvalHeadPose, CaptureWithoutHeadTruthSaysHowToAddIt) {
  const fs::path old_capture = dir_->path() / "old_capture";
  fs::copy(capture_, old_capture, fs::copy_options::recursive);
  fs::remove_all(old_capture / "groundtruth" / "head");
  const CommandResult r =
      RunCommand(Hair4d("eval --quiet --capture " + old_capture.string() + " --out " +
                        out_.string() + " --json " + (dir_->path() / "old.json").string()));
  testing::ExpectError(
      r, (old_capture / "groundtruth" / "head").string() + ": no true head poses to score");
  EXPECT_NE(r.output.find("resume `hair4d synth`"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace hair4d
