// `hair4d eval` of hair strands on a small synthetic capture: the capture's true strands
// (and true depth of cam0) stand in for a reconstruction, so every figure has a known
// answer: precision and recall 1, no displacement error, the truth's jitter; the strands
// block and its printed summary, and the strand pictures of the first and last frame.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/io/vtk_polydata.h"
#include "core/strands/strand_set.h"
#include "core/util/file_util.h"
#include "tests/support/temp_dir.h"

namespace hair4d {
namespace {

namespace fs = std::filesystem;
using testing::CommandResult;
using testing::RunCommand;

constexpr int kFrames = 3;
constexpr int kCameras = 4;
constexpr int kStrands = 500;
const char* const kSynthArgs = " --preset demo --width 160 --height 120 --quiet";
constexpr double kTolerance = 1e-6;
constexpr double kMaxDisplacementError_mm = 1e-3;  // float32 strand points

using testing::Hair4d;

// The true strands of frame f as a strand set: strand i keeps id i and its points.
StrandSet TrueStrandSet(const fs::path& capture, int f) {
  const PolyData truth =
      ReadPolyData(capture / "groundtruth" / "strands" / FrameFileName(f, ".vtp"));
  StrandSet set;
  set.frame = f;
  set.time_s = f / 100.0;
  for (const std::vector<int>& line : truth.lines) {
    Strand strand;
    strand.id = set.next_id++;
    for (int index : line) {
      strand.points.push_back(truth.points[index].cast<float>());
      strand.confidence.push_back(1.0f);
      strand.velocity.push_back(Eigen::Vector3f::Zero());
    }
    strand.directions = PolylineTangents(strand.points);
    set.strands.push_back(std::move(strand));
  }
  return set;
}

class EvalStrands : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir();
    capture_ = dir_->path() / "capture";
    out_ = dir_->path() / "out";
    const CommandResult r = RunCommand(Hair4d("synth --out " + capture_.string() + " --frames " +
                                              std::to_string(kFrames) + " --strands " +
                                              std::to_string(kStrands) + kSynthArgs));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    for (int f = 0; f < kFrames; ++f) {
      const fs::path depth = out_ / "depth" / "cam0" / FrameFileName(f, ".exr");
      fs::create_directories(depth.parent_path());
      fs::copy_file(capture_ / "groundtruth" / "depth" / "cam0" / FrameFileName(f, ".exr"), depth);
      const StrandSet set = TrueStrandSet(capture_, f);
      WritePolyData(out_ / "strands" / ("strands_" + FrameFileName(f, ".vtp")),
                    StrandSetToPolyData(set));
    }
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }

  static CommandResult Eval(const std::string& options, const fs::path& json) {
    return RunCommand(Hair4d("eval --quiet --capture " + capture_.string() + " --out " +
                             out_.string() + " --json " + json.string() + options));
  }

  static testing::TempDir* dir_;
  static fs::path capture_, out_;
  testing::TempDir local_;
};

testing::TempDir* EvalStrands::dir_ = nullptr;
fs::path EvalStrands::capture_, EvalStrands::out_;

TEST_F(EvalStrands, TrueStrandsScoreAsTheTruthWithPicturesOfTheFirstAndLastFrame) {
  const fs::path json_path = local_.path() / "eval.json";
  const CommandResult r = Eval("", json_path);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json eval = nlohmann::json::parse(ReadFile(json_path));
  ASSERT_TRUE(eval.contains("strands")) << r.output;
  const nlohmann::json& summary = eval["strands"]["summary"];
  EXPECT_EQ(eval["strands"]["frames"].size(), static_cast<size_t>(kFrames));
  EXPECT_EQ(summary["frames"].get<int>(), kFrames);
  EXPECT_EQ(summary["strands"].get<double>(), kStrands);
  EXPECT_EQ(summary["active_strands"].get<double>(), kStrands);
  EXPECT_NEAR(summary["precision_2mm_20deg"].get<double>(), 1.0, kTolerance);
  EXPECT_NEAR(summary["recall_2mm_20deg"].get<double>(), 1.0, kTolerance);
  EXPECT_GT(summary["truth_visible_share"].get<double>(), 0.0);
  EXPECT_LT(summary["truth_visible_share"].get<double>(), 1.0);
  EXPECT_TRUE(summary["ids_constant"].get<bool>());
  EXPECT_EQ(summary["strand_ids"].get<int>(), kStrands);
  EXPECT_LT(summary["displacement_error_last_median_mm"].get<double>(), kMaxDisplacementError_mm);
  EXPECT_LT(summary["displacement_error_last_p90_mm"].get<double>(), kMaxDisplacementError_mm);
  EXPECT_GT(summary["true_motion_last_median_mm"].get<double>(), 0.0);
  EXPECT_NEAR(summary["jitter_mm"].get<double>(), summary["jitter_truth_mm"].get<double>(),
              kMaxDisplacementError_mm);
  EXPECT_NE(r.output.find("strands, 3 frames"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("ids constant: yes"), std::string::npos) << r.output;

  for (int c = 0; c < kCameras; ++c) {
    const fs::path folder = local_.path() / "eval" / ("cam" + std::to_string(c));
    for (int f = 0; f < kFrames; ++f) {
      const fs::path picture = folder / (FrameFileName(f, "") + "_strands.png");
      EXPECT_EQ(fs::exists(picture), f == 0 || f == kFrames - 1) << picture;
    }
    const cv::Mat image = cv::imread((folder / "000000_strands.png").string());
    EXPECT_EQ(image.size(), cv::Size(160, 120));
  }
}

TEST_F(EvalStrands, NoStrandsSkipsThem) {
  const fs::path json_path = local_.path() / "eval.json";
  const CommandResult r = Eval(" --no-strands", json_path);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json eval = nlohmann::json::parse(ReadFile(json_path));
  EXPECT_FALSE(eval.contains("strands"));
  EXPECT_TRUE(eval.contains("references"));
  EXPECT_EQ(r.output.find("strands, "), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(local_.path() / "eval" / "cam0" / "000000_strands.png"));
  EXPECT_TRUE(fs::exists(local_.path() / "eval" / "cam0" / "000000_depth_error.png"));
}

}  // namespace
}  // namespace hair4d
