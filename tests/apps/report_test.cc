// `hair4d report OUT` end to end on a small real run (synth, run, eval): the page and its
// pictures, the sections eval.json and run.json's chunks add, and the errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "core/io/exr_map.h"
#include "core/util/file_util.h"
#include "pipeline/python_env.h"
#include "tests/support/temp_dir.h"

namespace hair4d {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::CommandResult;
using testing::RunCommand;

// Small and quick, but a real run: 4 cameras, orientation previews, strands, eval.
constexpr int kFrames = 3;
const char* const kSynthArgs = " --preset demo --width 160 --height 120 --strands 1500 --quiet";
// At 160x120 a pixel is 4x the size at 640x480: the strands' support radius grows with it.
const char* const kRunArgs = " --save-orientation --strand-support-radius-m 0.008 --quiet";
constexpr double kDepthRangeTolerance_mm = 1e-3;

using testing::Hair4d;

void WriteJson(const fs::path& path, const json& value) { std::ofstream(path) << value.dump(2); }

// Every src="..." and href="..." of the page.
std::vector<std::string> References(const std::string& page) {
  std::vector<std::string> found;
  const std::regex reference(R"((?:src|href)\s*=\s*"([^"]*)\")", std::regex::icase);
  for (auto it = std::sregex_iterator(page.begin(), page.end(), reference);
       it != std::sregex_iterator(); ++it) {
    found.push_back((*it)[1].str());
  }
  return found;
}

class ReportCommand : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir();
    capture_ = dir_->path() / "capture";
    out_ = dir_->path() / "out";
    for (const std::string& command :
         {"synth --out " + capture_.string() + " --frames " + std::to_string(kFrames) + kSynthArgs,
          "run --capture " + capture_.string() + " --out " + out_.string() + kRunArgs,
          "eval --capture " + capture_.string() + " --out " + out_.string() + " --quiet"}) {
      const CommandResult r = RunCommand(Hair4d(command));
      ASSERT_EQ(r.exit_code, 0) << command << "\n" << r.output;
    }
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }

  // A private copy of the run (without an earlier report) that a test may change.
  fs::path CopyRun() const {
    const fs::path copy = local_.path() / "out";
    fs::copy(out_, copy, fs::copy_options::recursive);
    fs::remove_all(copy / "report");
    return copy;
  }

  static CommandResult MakeReport(const fs::path& out, const std::string& options = "") {
    return RunCommand(Hair4d("report " + out.string() + " --quiet" + options));
  }

  // The page at `html`, after checking that it is self-contained: each src/href names a
  // file in its folder, no script, no network; each PNG there decodes and is not blank.
  static std::string SelfContainedPage(const fs::path& html) {
    const std::string page = ReadFile(html);
    EXPECT_EQ(page.find("<script"), std::string::npos);
    EXPECT_EQ(page.find("http"), std::string::npos);
    const std::vector<std::string> references = References(page);
    EXPECT_FALSE(references.empty());
    for (const std::string& reference : references) {
      EXPECT_EQ(fs::path(reference).filename().string(), reference) << "not in the folder";
      EXPECT_TRUE(fs::is_regular_file(html.parent_path() / reference)) << reference;
    }
    for (const auto& entry : fs::directory_iterator(html.parent_path())) {
      if (entry.path().extension() != ".png") continue;
      const cv::Mat image = cv::imread(entry.path().string(), cv::IMREAD_COLOR);
      EXPECT_FALSE(image.empty()) << entry.path();
      if (image.empty()) continue;
      cv::Scalar mean, stddev;
      cv::meanStdDev(image.reshape(1), mean, stddev);
      EXPECT_GT(stddev[0], 1.0) << entry.path() << " is blank";
      EXPECT_LE(image.cols, 1200) << entry.path();
    }
    return page;
  }

  static testing::TempDir* dir_;
  static fs::path capture_, out_;
  testing::TempDir local_;
};

testing::TempDir* ReportCommand::dir_ = nullptr;
fs::path ReportCommand::capture_, ReportCommand::out_;

TEST(ReportCommandLine, AnswersHelpWithItsOptions) {
  const CommandResult r = RunCommand(Hair4d("report --help"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  for (const char* option : {"OUT", "--html", "--python", "--thumbnail-frames", "--quiet"}) {
    EXPECT_NE(r.output.find(option), std::string::npos) << option << "\n" << r.output;
  }
  EXPECT_NE(RunCommand(Hair4d("--help")).output.find("report"), std::string::npos);
}

TEST_F(ReportCommand, WritesASelfContainedPageOfARunWithEval) {
  const fs::path out = CopyRun();
  const CommandResult r = MakeReport(out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const fs::path html = out / "report" / "index.html";
  EXPECT_NE(r.output.find("report: wrote " + html.string()), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("open it in a web browser"), std::string::npos) << r.output;
  ASSERT_TRUE(fs::exists(html));
  const std::string page = SelfContainedPage(html);
  for (const char* title : {"Time and memory", "Seconds per frame by stage", "Peak memory",
                            "Accuracy against the ground truth", "Accuracy over frames",
                            "Tracked sequence", "Hair strands", "Pictures", "No warnings"}) {
    EXPECT_NE(page.find(title), std::string::npos) << title;
  }
  const std::vector<std::string> references = References(page);
  const std::set<std::string> referenced(references.begin(), references.end());
  for (const char* figure :
       {"report_seconds.png", "report_accuracy.png", "report_sequence.png", "report_strands.png"}) {
    EXPECT_EQ(referenced.count(figure), 1u) << figure;
  }
  // Every frame (3 <= --thumbnail-frames' default) has the depth map and orientation preview
  // of cam0, the reference view; eval's error images are there too.
  for (int f = 0; f < kFrames; ++f) {
    EXPECT_EQ(referenced.count("depth_cam0_" + FrameFileName(f, ".png")), 1u) << f;
    EXPECT_EQ(referenced.count("orientation_cam0_" + FrameFileName(f, ".png")), 1u) << f;
  }
  EXPECT_EQ(referenced.count("eval_cam0_000000_depth_error.png"), 1u);
  EXPECT_EQ(referenced.count("eval_cam1_000000_strands.png"), 1u);

  // The depth caption gives the map's own valid range in mm.
  const json list = json::parse(ReadFile(out / "report" / "thumbnails.json"));
  const DepthMapFile depth = ReadDepthMap(out / "depth" / "cam0" / "000001.exr");
  double min_m = 1e9, max_m = 0;
  for (int y = 0; y < depth.depth_m.rows; ++y) {
    for (int x = 0; x < depth.depth_m.cols; ++x) {
      const float z = depth.depth_m.at<float>(y, x);
      if (std::isfinite(z)) min_m = std::min<double>(min_m, z), max_m = std::max<double>(max_m, z);
    }
  }
  bool found = false;
  for (const json& t : list["thumbnails"]) {
    if (t["file"] != "depth_cam0_000001.png") continue;
    found = true;
    EXPECT_NEAR(t["depth_min_mm"].get<double>(), min_m * 1e3, kDepthRangeTolerance_mm);
    EXPECT_NEAR(t["depth_max_mm"].get<double>(), max_m * 1e3, kDepthRangeTolerance_mm);
    char caption[128];
    std::snprintf(caption, sizeof(caption), "cam0, frame 1: depth, turbo: %.4g mm (blue) to",
                  t["depth_min_mm"].get<double>());
    EXPECT_NE(page.find(caption), std::string::npos) << caption;
  }
  EXPECT_TRUE(found);
}

TEST_F(ReportCommand, WithoutEvalJsonSaysHowToScoreTheRun) {
  const fs::path out = CopyRun();
  fs::remove(out / "eval.json");
  fs::remove_all(out / "eval");
  const CommandResult r = MakeReport(out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("no eval.json"), std::string::npos) << r.output;
  const std::string page = SelfContainedPage(out / "report" / "index.html");
  EXPECT_NE(page.find("No eval.json"), std::string::npos);
  EXPECT_NE(page.find("hair4d eval --capture " + capture_.string() + " --out " + out.string()),
            std::string::npos);
  EXPECT_EQ(page.find("Accuracy over frames"), std::string::npos);
  EXPECT_EQ(page.find("report_accuracy.png"), std::string::npos);
  EXPECT_EQ(page.find("eval_cam0"), std::string::npos);
  EXPECT_NE(page.find("report_seconds.png"), std::string::npos);
}

TEST_F(ReportCommand, ChunksOfAMergedRunShowAsBoundaries) {
  const fs::path out = CopyRun();
  ASSERT_EQ(MakeReport(out, " --html " + (local_ / "plain" / "index.html").string()).exit_code, 0);
  json run = json::parse(ReadFile(out / "run.json"));
  run["merge_seconds"] = 0.25;
  run["chunks"] = {{{"folder", "chunk_a"}, {"first_frame", 0}, {"end_frame", 2}},
                   {{"folder", "chunk_b"}, {"first_frame", 2}, {"end_frame", kFrames}}};
  WriteJson(out / "run.json", run);
  json eval = json::parse(ReadFile(out / "eval.json"));
  eval["sequence"]["chunk_boundaries"] = {{{"frame", 2},
                                           {"jump_median_mm", 0.75},
                                           {"true_motion_median_mm", 0.7},
                                           {"frame_motion_median_mm", 1.5},
                                           {"ratio", 0.5}}};
  WriteJson(out / "eval.json", eval);
  const CommandResult r = MakeReport(out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string page = SelfContainedPage(out / "report" / "index.html");
  EXPECT_NE(page.find("<td>chunk_a</td><td>0:2</td>"), std::string::npos);
  EXPECT_NE(page.find("<td>chunk_b</td><td>2:3</td>"), std::string::npos);
  EXPECT_NE(page.find("dashed lines in the plots over frames: before frame 2."), std::string::npos);
  EXPECT_NE(page.find("<h3>Chunk boundaries</h3>"), std::string::npos);
  EXPECT_NE(page.find("Merging the chunks (hair4d merge): 0.25 s."), std::string::npos);
  EXPECT_NE(page.find("<td>2</td><td>0.75</td><td>0.7</td><td>1.5</td><td>0.5</td>"),
            std::string::npos);
  // The boundary is drawn into every plot over frames.
  for (const char* figure : {"report_seconds.png", "report_accuracy.png", "report_strands.png"}) {
    const cv::Mat with = cv::imread((out / "report" / figure).string());
    const cv::Mat without = cv::imread((local_ / "plain" / figure).string());
    ASSERT_FALSE(with.empty() || without.empty()) << figure;
    ASSERT_EQ(with.size(), without.size()) << figure;
    EXPECT_GT(cv::norm(with, without, cv::NORM_L1), 0.0) << figure << " shows no boundary";
  }
}

TEST_F(ReportCommand, ThumbnailFramesAndHtmlChooseFramesAndFolder) {
  const fs::path out = CopyRun();
  const fs::path html = local_ / "elsewhere" / "run.html";
  const CommandResult r = MakeReport(out, " --thumbnail-frames 1 --html " + html.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_FALSE(fs::exists(out / "report"));
  const std::string page = SelfContainedPage(html);
  EXPECT_NE(page.find("depth_cam0_000000.png"), std::string::npos);
  EXPECT_EQ(page.find("depth_cam0_000001.png"), std::string::npos);
  EXPECT_EQ(page.find("depth_cam0_000002.png"), std::string::npos);
}

// The error cases need no real run: a run.json that records no frame will do.
void WriteMinimalRun(const fs::path& out) {
  fs::create_directories(out);
  WriteJson(out / "run.json", {{"command", "run"}, {"frames", json::object()}});
}

TEST(ReportCommandLine, RunWithoutFramesStillGetsAPageSayingSo) {
  testing::TempDir dir;
  WriteMinimalRun(dir.path());
  const CommandResult r = RunCommand(Hair4d("report " + dir.path().string() + " --quiet"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("(0 pictures of 0 frames; no eval.json)"), std::string::npos) << r.output;
  const std::string page = ReadFile(dir / "report" / "index.html");
  EXPECT_NE(page.find("run.json has no per-frame seconds."), std::string::npos);
  EXPECT_NE(page.find("No depth maps, orientation previews or error images to show."),
            std::string::npos);
  EXPECT_NE(page.find("No eval.json"), std::string::npos);
  EXPECT_TRUE(References(page).empty());
}

TEST(ReportErrors, FolderWithoutRunJsonNamesItAndTheCommandsThatWriteIt) {
  testing::TempDir dir;
  const CommandResult r = RunCommand(Hair4d("report " + dir.path().string()));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.output, "error: " + (dir / "run.json").string() +
                          ": missing: `hair4d run` (or `hair4d reconstruct`) writes it; make the "
                          "report of the folder such a command wrote (its --out)\n");
}

TEST(ReportErrors, CorruptJsonIsNamed) {
  for (const char* name : {"run.json", "eval.json", "strands.json", "track.json"}) {
    testing::TempDir dir;
    WriteMinimalRun(dir.path());
    std::ofstream(dir / name) << "{\"frames\": ";
    const CommandResult r = RunCommand(Hair4d("report " + dir.path().string()));
    EXPECT_EQ(r.exit_code, 2) << name;
    EXPECT_EQ(r.output.rfind("error: " + (dir / name).string() + ": not valid JSON: ", 0), 0u)
        << r.output;
    EXPECT_FALSE(fs::exists(dir / "report" / "index.html")) << name;
  }
}

TEST(ReportErrors, PythonWithoutMatplotlibSaysHowToInstallIt) {
  testing::TempDir dir;
  WriteMinimalRun(dir.path());
  // A Python that sees no site packages, so no matplotlib, whatever this machine has.
  const fs::path python = dir / "bare_python";
  std::ofstream(python) << "#!/bin/sh\nexec python3 -I -S \"$@\"\n";
  fs::permissions(python, fs::perms::owner_all);
  const CommandResult r =
      RunCommand(Hair4d("report " + dir.path().string() + " --python " + python.string()));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.output, "error: " + python.string() +
                          ": cannot import matplotlib (Python package matplotlib); install it "
                          "with scripts/setup.sh, or " +
                          python.string() + " -m pip install " + PinnedRequirement("matplotlib") +
                          "\n");
  EXPECT_FALSE(fs::exists(dir / "report" / "index.html"));
}

TEST(ReportErrors, PythonThatDoesNotRunIsAClearError) {
  testing::TempDir dir;
  WriteMinimalRun(dir.path());
  const CommandResult r =
      RunCommand(Hair4d("report " + dir.path().string() + " --python /nonexistent/python3"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.output, "error: /nonexistent/python3: cannot run: No such file or directory\n");
}

TEST(ReportCommandLine, BadThumbnailFramesIsRefused) {
  const CommandResult r = RunCommand(Hair4d("report /tmp --thumbnail-frames 0"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--thumbnail-frames"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace hair4d
