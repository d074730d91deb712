// End-to-end tests of the hair4d command line on a small synthetic capture:
// every subcommand answers --help; synth → reconstruct → track → eval works;
// every bad input of the issues gives a clear message naming the file and loses
// nothing already written; a killed run resumes without redoing frames and
// gives the same outputs as an uninterrupted one.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <thread>

#include "core/io/exr_map.h"
#include "core/io/vtk_polydata.h"
#include "core/orientation/orientation_field.h"
#include "core/util/file_util.h"
#include "core/util/statistics.h"
#include "tests/support/full_disk.h"
#include "tests/support/temp_dir.h"

namespace hair4d {
namespace {

namespace fs = std::filesystem;
using testing::CommandResult;
using testing::RunCommand;

// Small and quick, but a real capture: 4 cameras, masks, ground truth.
constexpr int kFrames = 4;
const char* const kSynthArgs = " --preset demo --width 160 --height 120 --strands 1500 --quiet";

using testing::Hair4d;

class Pipeline : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir();
    capture_ = dir_->path() / "capture";
    const CommandResult r = RunCommand(Hair4d("synth --out " + capture_.string() + " --frames " +
                                              std::to_string(kFrames) + kSynthArgs));
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }

  // A private copy of the capture that a test may damage.
  fs::path CopyCapture(const std::string& name) const {
    const fs::path copy = local_.path() / name;
    fs::copy(capture_, copy, fs::copy_options::recursive);
    return copy;
  }

  static testing::TempDir* dir_;
  static fs::path capture_;
  testing::TempDir local_;
};

testing::TempDir* Pipeline::dir_ = nullptr;
fs::path Pipeline::capture_;

using testing::ExpectError;

// Names and sizes of every file below `dir`, to prove nothing was lost.
std::map<std::string, uintmax_t> Snapshot(const fs::path& dir) {
  std::map<std::string, uintmax_t> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) files[fs::relative(e.path(), dir).string()] = e.file_size();
  }
  return files;
}

TEST(CommandLine, EverySubcommandAnswersHelp) {
  for (const std::string sub : {"synth", "calibrate", "reconstruct", "track", "run", "eval"}) {
    const CommandResult r = RunCommand(Hair4d(sub + " --help"));
    EXPECT_EQ(r.exit_code, 0) << sub << "\n" << r.output;
    EXPECT_NE(r.output.find("--"), std::string::npos) << sub;
  }
  const CommandResult top = RunCommand(Hair4d("--help"));
  EXPECT_EQ(top.exit_code, 0);
  EXPECT_NE(top.output.find("reconstruct"), std::string::npos);
}

TEST(CommandLine, UnknownOptionIsAClearError) {
  const CommandResult r = RunCommand(Hair4d("reconstruct --capture x --out y --no-such-option"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("no-such-option"), std::string::npos) << r.output;
}

TEST_F(Pipeline, ReconstructTrackAndEvalProduceTheDocumentedOutputs) {
  const fs::path out = local_.path() / "recon";
  CommandResult r = RunCommand(Hair4d("reconstruct --quiet --save-orientation --capture " +
                                      capture_.string() + " --out " + out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (int f = 0; f < kFrames; ++f) {
    EXPECT_TRUE(fs::exists(out / "depth" / "cam0" / FrameFileName(f, ".exr")));
    EXPECT_TRUE(fs::exists(out / "meshes" / FrameFileName(f, ".vtp")));
    EXPECT_TRUE(fs::exists(out / "orientation" / "cam0" / FrameFileName(f, ".png")));
  }
  const DepthMapFile depth = ReadDepthMap(out / "depth" / "cam0" / "000000.exr");
  EXPECT_EQ(depth.header.camera, "cam0");
  EXPECT_EQ(depth.header.frame, 0);
  EXPECT_GT(cv::countNonZero(depth.depth_m == depth.depth_m), 500) << "too few valid depths";

  const nlohmann::json run = nlohmann::json::parse(ReadFile(out / "run.json"));
  EXPECT_EQ(run["frames"].size(), static_cast<size_t>(kFrames));
  EXPECT_GT(run["seconds_total"]["cost"].get<double>(), 0.0);

  r = RunCommand(Hair4d("track --quiet --recon " + out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::vector<PvdEntry> pvd = ReadPvd(out / "sequence" / "hair.pvd");
  ASSERT_EQ(pvd.size(), static_cast<size_t>(kFrames));
  for (int f = 0; f < kFrames; ++f) EXPECT_DOUBLE_EQ(pvd[f].time_s, f / 100.0);
  const PolyData first = ReadPolyData(out / "sequence" / pvd[0].file);
  for (const std::string array : {"vertex_id", "normal", "confidence", "velocity"}) {
    EXPECT_NE(first.FindArray(array), nullptr) << array;
  }

  r = RunCommand(Hair4d("eval --quiet --capture " + capture_.string() + " --out " + out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json eval = nlohmann::json::parse(ReadFile(out / "eval.json"));
  const auto& summary = eval["references"]["cam0"]["summary"]["reconstruction"];
  EXPECT_GT(summary["completeness_5mm"].get<double>(), 0.0);
  EXPECT_TRUE(summary["accuracy_median_mm"].is_number());
  EXPECT_TRUE(summary["f_score_2mm"].is_number());
  EXPECT_NE(r.output.find("smoothed truth"), std::string::npos);
  // The direction maps and the oriented points (written by default) are scored too.
  const auto& direction = eval["references"]["cam0"]["summary"]["direction"];
  ASSERT_TRUE(direction.is_object()) << r.output;
  EXPECT_GT(direction["points"].get<double>(), 0.0);
  EXPECT_LE(direction["median_error_deg"].get<double>(), 90.0);
  ASSERT_TRUE(eval.contains("fused_points")) << r.output;
  EXPECT_EQ(eval["fused_points"]["frames"].size(), static_cast<size_t>(kFrames));
  EXPECT_GT(eval["fused_points"]["summary"]["completeness_5mm"].get<double>(), 0.0);
  EXPECT_NE(r.output.find("fused points"), std::string::npos) << r.output;
  // The first frame's error images, beside eval.json.
  for (const std::string name : {"depth_error", "direction_error"}) {
    const cv::Mat image =
        cv::imread((out / "eval" / "cam0" / ("000000_" + name + ".png")).string());
    EXPECT_EQ(image.rows, depth.depth_m.rows) << name;
  }
  EXPECT_FALSE(fs::exists(out / "eval" / "cam0" / "000001_depth_error.png"));
  const auto& orientation = eval["references"]["cam0"]["summary"]["orientation"];
  const auto& orientation_reference =
      eval["references"]["cam0"]["summary"]["orientation_smoothed_truth_5x5"];
  ASSERT_TRUE(orientation.is_object()) << r.output;
  ASSERT_TRUE(orientation_reference.is_object()) << r.output;
  EXPECT_GT(orientation["median_error_deg"].get<double>(), 0.0);
  EXPECT_GT(orientation_reference["median_error_deg"].get<double>(), 0.0);
  // The tracked sequence is scored too.
  const auto& sequence = eval["sequence"];
  ASSERT_TRUE(sequence.is_object()) << r.output;
  EXPECT_TRUE(sequence["topology_constant"].is_boolean());
  EXPECT_GE(sequence["jitter_truth_mm"].get<double>(), 0.0);
  EXPECT_TRUE(sequence["displacement_error_median_mm"].is_number());
  // The tracked mesh's coverage of what cam0 sees, beside the independent meshes'.
  for (const char* key : {"mesh_coverage_5mm", "independent_mesh_coverage_5mm"}) {
    ASSERT_TRUE(sequence[key].is_number()) << key;
    EXPECT_GT(sequence[key].get<double>(), 0.0) << key;
    EXPECT_LE(sequence[key].get<double>(), 1.0) << key;
  }
  // Each vertex's displacement error, on the last frame's mesh: the figure is their median.
  const PolyData last = ReadPolyData(out / "sequence" / pvd.back().file);
  const PolyData error_mesh = ReadPolyData(out / "eval" / "displacement_error.vtp");
  ASSERT_EQ(error_mesh.points.size(), last.points.size());
  EXPECT_EQ(sequence["vertices"].get<size_t>(), last.points.size());
  EXPECT_EQ(error_mesh.triangles, last.triangles);
  const PointArray* error_mm = error_mesh.FindArray("displacement_error_mm");
  const PointArray* error_vector = error_mesh.FindArray("displacement_error");
  ASSERT_NE(error_mm, nullptr);
  ASSERT_NE(error_vector, nullptr);
  ASSERT_NE(error_mesh.FindArray("true_displacement"), nullptr);
  ASSERT_NE(error_mesh.FindArray("truth_distance_mm"), nullptr);
  std::vector<double> errors = error_mm->values;
  for (size_t i = 0; i < errors.size(); ++i) {
    const Eigen::Vector3d e(error_vector->values[3 * i], error_vector->values[3 * i + 1],
                            error_vector->values[3 * i + 2]);
    EXPECT_NEAR(e.norm() * 1e3, errors[i], 1e-3) << "vertex " << i;
  }
  EXPECT_NEAR(Quantile(errors, 0.5), sequence["displacement_error_median_mm"].get<double>(), 1e-3);
  EXPECT_GT(*std::max_element(errors.begin(), errors.end()), 0.0);

  // --sequence-only scores the sequence alone, to the same figures.
  const fs::path sequence_json = local_.path() / "sequence_only.json";
  r = RunCommand(Hair4d("eval --quiet --sequence-only --capture " + capture_.string() + " --out " +
                        out.string() + " --json " + sequence_json.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json only = nlohmann::json::parse(ReadFile(sequence_json));
  EXPECT_FALSE(only.contains("references"));
  EXPECT_FALSE(only.contains("fused_points"));
  EXPECT_EQ(only["sequence"]["jitter_mm"], sequence["jitter_mm"]);
  EXPECT_EQ(only["sequence"]["displacement_error_median_mm"],
            sequence["displacement_error_median_mm"]);
  // Without a sequence it says which file is missing.
  fs::remove_all(out / "sequence");
  r = RunCommand(Hair4d("eval --quiet --sequence-only --capture " + capture_.string() + " --out " +
                        out.string() + " --json " + sequence_json.string()));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("hair.pvd"), std::string::npos) << r.output;
}

TEST_F(Pipeline, SavedOrientationIsTheMatchingFieldAveragedAsAsked) {
  const fs::path raw = local_.path() / "raw", averaged = local_.path() / "averaged";
  for (const auto& [out, sigma] : {std::pair{raw, "0"}, std::pair{averaged, "2"}}) {
    const CommandResult r = RunCommand(
        Hair4d("reconstruct --quiet --frames 0:1 --save-orientation "
               "--orientation-output-smoothing-sigma-px " +
               std::string(sigma) + " --capture " + capture_.string() + " --out " + out.string()));
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  const OrientationFile matching = ReadOrientationField(raw / "orientation/cam0/000000.exr");
  const OrientationFile written = ReadOrientationField(averaged / "orientation/cam0/000000.exr");
  OrientationField field;
  field.re = matching.re;
  field.im = matching.im;
  field.confidence = matching.confidence;
  field.theta = cv::Mat::zeros(matching.re.size(), CV_32F);
  const cv::Mat mask =
      cv::imread((capture_ / "masks/cam0/000000.png").string(), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(mask.empty());
  cv::compare(mask, 0, field.mask, cv::CMP_GT);
  const OrientationField expected =
      SmoothOrientationField(field, 2.0, SmoothedConfidence::kCoherence);
  EXPECT_LT(cv::norm(written.re, expected.re, cv::NORM_INF), 1e-6);
  EXPECT_LT(cv::norm(written.im, expected.im, cv::NORM_INF), 1e-6);
  EXPECT_LT(cv::norm(written.confidence, expected.confidence, cv::NORM_INF), 1e-6);
  EXPECT_GT(cv::norm(written.re, matching.re, cv::NORM_INF), 0.01) << "nothing was averaged";
  const nlohmann::json run = nlohmann::json::parse(ReadFile(averaged / "run.json"));
  EXPECT_EQ(run["options"]["orientation_output_smoothing_sigma_px"].get<double>(), 2.0)
      << run["options"];
}

TEST_F(Pipeline, UnknownReferenceCameraIsAClearError) {
  ExpectError(RunCommand(Hair4d("reconstruct --capture " + capture_.string() + " --out " +
                                (local_.path() / "o").string() + " --reference cam9")),
              "camera 'cam9' is not in");
}

TEST_F(Pipeline, OutOfRangeFramesAreAClearError) {
  ExpectError(RunCommand(Hair4d("reconstruct --capture " + capture_.string() + " --out " +
                                (local_.path() / "o").string() + " --frames 2:99")),
              "--frames");
  ExpectError(RunCommand(Hair4d("reconstruct --capture " + capture_.string() + " --out " +
                                (local_.path() / "o").string() + " --frames 3:1")),
              "--frames");
}

TEST_F(Pipeline, MissingFrameNamesTheFile) {
  const fs::path capture = CopyCapture("missing");
  fs::remove(capture / "cam1" / "000002.png");
  ExpectError(RunCommand(Hair4d("reconstruct --capture " + capture.string() + " --out " +
                                (local_.path() / "o").string())),
              "000002.png");
}

TEST_F(Pipeline, CorruptFrameNamesTheFileAndKeepsEarlierFrames) {
  const fs::path capture = CopyCapture("corrupt");
  const fs::path frame = capture / "cam2" / "000002.png";
  fs::resize_file(frame, fs::file_size(frame) / 3);
  const fs::path out = local_.path() / "o";
  const CommandResult r = RunCommand(
      Hair4d("reconstruct --quiet --capture " + capture.string() + " --out " + out.string()));
  ExpectError(r, "000002.png");
  // Frames before the bad one were finished and are still there, complete.
  EXPECT_NO_THROW(ReadDepthMap(out / "depth" / "cam0" / "000001.exr"));
  EXPECT_FALSE(fs::exists(out / "depth" / "cam0" / "000002.exr"));
}

TEST_F(Pipeline, FrameOfTheWrongSizeNamesTheFileAndBothSizes) {
  const fs::path capture = CopyCapture("size");
  const cv::Mat small(60, 80, CV_8UC3, cv::Scalar(0, 0, 0));
  ASSERT_TRUE(cv::imwrite((capture / "cam3" / "000000.png").string(), small));
  const CommandResult r = RunCommand(Hair4d("reconstruct --capture " + capture.string() +
                                            " --out " + (local_.path() / "o").string()));
  ExpectError(r, "000000.png");
  EXPECT_NE(r.output.find("80x60"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("160x120"), std::string::npos) << r.output;
}

TEST_F(Pipeline, StreamsOfDifferentLengthsAreRefused) {
  const fs::path capture = CopyCapture("unsync");
  fs::remove(capture / "cam2" / FrameFileName(kFrames - 1, ".png"));
  const CommandResult r = RunCommand(Hair4d("reconstruct --capture " + capture.string() +
                                            " --out " + (local_.path() / "o").string()));
  ExpectError(r, "cam2");
  EXPECT_NE(r.output.find(std::to_string(kFrames - 1)), std::string::npos) << r.output;
}

TEST_F(Pipeline, MalformedCalibrationNamesTheFileAndField) {
  const fs::path capture = CopyCapture("rig");
  std::string rig = ReadFile(capture / "rig.json");
  const size_t k = rig.find("\"K\"");
  ASSERT_NE(k, std::string::npos);
  const size_t open = rig.find('[', k);
  rig.replace(open + 1, rig.find(',', open) - open - 1, "-830.0");
  WriteFileAtomically(capture / "rig.json", rig);
  const CommandResult r = RunCommand(Hair4d("reconstruct --capture " + capture.string() +
                                            " --out " + (local_.path() / "o").string()));
  ExpectError(r, "rig.json");
  EXPECT_NE(r.output.find("focal"), std::string::npos) << r.output;
}

TEST_F(Pipeline, NoHairInViewGivesAnEmptyDepthMapAndAWarning) {
  const fs::path capture = CopyCapture("nohair");
  const cv::Mat empty(120, 160, CV_8U, cv::Scalar(0));
  for (const std::string cam : {"cam0", "cam1", "cam2", "cam3"}) {
    ASSERT_TRUE(cv::imwrite((capture / "masks" / cam / "000001.png").string(), empty));
  }
  const fs::path out = local_.path() / "o";
  const CommandResult r = RunCommand(Hair4d("reconstruct --quiet --capture " + capture.string() +
                                            " --out " + out.string() + " --frames 0:3"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("warning: frame 1: no hair in view"), std::string::npos) << r.output;
  const DepthMapFile depth = ReadDepthMap(out / "depth" / "cam0" / "000001.exr");
  EXPECT_EQ(cv::countNonZero(depth.depth_m == depth.depth_m), 0);
  const nlohmann::json run = nlohmann::json::parse(ReadFile(out / "run.json"));
  EXPECT_TRUE(run["frames"]["1"]["views"]["cam0"]["no_hair"].get<bool>());
  EXPECT_FALSE(run["warnings"].empty());
}

TEST_F(Pipeline, OneReferenceViewIsCheckedAgainstSupportMapsByDefault) {
  const fs::path out = local_.path() / "support";
  ASSERT_EQ(RunCommand(Hair4d("reconstruct --quiet --frames 0:2 --capture " + capture_.string() +
                              " --out " + out.string()))
                .exit_code,
            0);
  const nlohmann::json run = nlohmann::json::parse(ReadFile(out / "run.json"));
  EXPECT_TRUE(run["options"]["free_space_check"].get<bool>()) << run["options"].dump();
  EXPECT_EQ(run["options"]["free_space_min_gap_m"].get<double>(), 0.06) << run["options"].dump();
  EXPECT_EQ(run["options"]["support_level"].get<int>(), 1) << run["options"].dump();
  EXPECT_EQ(run["options"]["support_interval"].get<int>(), 3) << run["options"].dump();
  EXPECT_TRUE(run["options"]["occlusion_widening"].get<bool>()) << run["options"].dump();
  EXPECT_EQ(run["options"]["occlusion_min_gap_m"].get<double>(), 0.04) << run["options"].dump();
  EXPECT_FALSE(run["options"]["occlusion_check"].get<bool>()) << run["options"].dump();
  EXPECT_EQ(run["options"]["occlusion_min_views"].get<int>(), 2) << run["options"].dump();
  // Frame 0 solves every support map; frame 1 (propagated) only camera v with
  // (1 + v) % 3 == 0, and carries the others forward.
  EXPECT_EQ(run["frames"]["0"]["support_solved"], nlohmann::json({"cam1", "cam2", "cam3"}));
  EXPECT_EQ(run["frames"]["1"]["support_solved"], nlohmann::json({"cam2"}));
  EXPECT_FALSE(fs::exists(out / "depth" / "cam1")) << "support maps are not depth outputs";
  EXPECT_FALSE(fs::exists(out / "support" / "cam0"));
  for (const std::string cam : {"cam1", "cam2", "cam3"}) {
    const DepthMapFile support = ReadDepthMap(out / "support" / cam / "000001.exr");
    EXPECT_EQ(support.depth_m.cols, 80) << cam;  // half the capture's 160 columns
    EXPECT_EQ(support.header.camera, cam);
  }
  for (const std::string frame : {"0", "1"}) {
    EXPECT_TRUE(run["frames"][frame]["seconds"].contains("support"));
    const nlohmann::json& view = run["frames"][frame]["views"]["cam0"];
    const DepthMapFile depth =
        ReadDepthMap(out / "depth" / "cam0" / FrameFileName(std::stoi(frame), ".exr"));
    EXPECT_EQ(view["valid_pixels"].get<int>(), cv::countNonZero(depth.depth_m == depth.depth_m));
    // The map before the check: the depth map plus the pixels the check dropped.
    const DepthMapFile unchecked =
        ReadDepthMap(out / "unchecked" / "cam0" / FrameFileName(std::stoi(frame), ".exr"));
    const cv::Mat kept = depth.depth_m == depth.depth_m;
    EXPECT_EQ(cv::countNonZero(unchecked.depth_m == unchecked.depth_m),
              cv::countNonZero(kept) + view["free_space_dropped_pixels"].get<int>());
    EXPECT_EQ(view["occlusion_dropped_pixels"].get<int>(), 0);  // the drop is off by default
    EXPECT_EQ(cv::norm(unchecked.depth_m, depth.depth_m, cv::NORM_INF, kept), 0.0);
  }
  // Frame 1 predicts from frame 0's map before the check: with that file blanked, it
  // has no prediction.
  EXPECT_GT(run["frames"]["1"]["views"]["cam0"]["predicted_pixels"].get<int>(), 0);
  const fs::path blank = local_.path() / "support_blank";
  ASSERT_EQ(RunCommand(Hair4d("reconstruct --quiet --frames 0:1 --support-interval 1 --capture " +
                              capture_.string() + " --out " + blank.string()))
                .exit_code,
            0);
  const fs::path first = blank / "unchecked" / "cam0" / "000000.exr";
  DepthMapFile file = ReadDepthMap(first);
  file.depth_m.setTo(std::numeric_limits<float>::quiet_NaN());
  WriteDepthMap(first, file);
  ASSERT_EQ(RunCommand(Hair4d("reconstruct --quiet --frames 0:2 --support-interval 1 --capture " +
                              capture_.string() + " --out " + blank.string()))
                .exit_code,
            0);
  const nlohmann::json blank_run = nlohmann::json::parse(ReadFile(blank / "run.json"));
  EXPECT_EQ(blank_run["frames"]["1"]["views"]["cam0"]["predicted_pixels"].get<int>(), 0);
  EXPECT_EQ(blank_run["frames"]["1"]["support_solved"], nlohmann::json({"cam1", "cam2", "cam3"}));
  const fs::path off = local_.path() / "support_off";
  ASSERT_EQ(RunCommand(Hair4d("reconstruct --quiet --frames 0:1 --no-free-space-check "
                              "--no-occlusion-widening --capture " +
                              capture_.string() + " --out " + off.string()))
                .exit_code,
            0);
  const nlohmann::json run_off = nlohmann::json::parse(ReadFile(off / "run.json"));
  EXPECT_FALSE(run_off["frames"]["0"]["seconds"].contains("support"));
  EXPECT_EQ(run_off["frames"]["0"]["views"]["cam0"]["free_space_dropped_pixels"].get<int>(), 0);
  EXPECT_FALSE(run_off["frames"]["0"].contains("support_solved"));
  EXPECT_FALSE(fs::exists(off / "unchecked"));
  EXPECT_FALSE(fs::exists(off / "support"));
  const CommandResult bad =
      RunCommand(Hair4d("reconstruct --support-level 4 --capture " + capture_.string() + " --out " +
                        (local_.path() / "o").string()));
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.output.find("--support-level"), std::string::npos) << bad.output;
  const CommandResult bad_interval =
      RunCommand(Hair4d("reconstruct --support-interval 0 --capture " + capture_.string() +
                        " --out " + (local_.path() / "o").string()));
  EXPECT_NE(bad_interval.exit_code, 0);
  EXPECT_NE(bad_interval.output.find("--support-interval"), std::string::npos)
      << bad_interval.output;
  EXPECT_FALSE(fs::exists(local_.path() / "o"));
}

// The occlusion test with one reference view (view_support.h, CheckOcclusion): with
// label propagation, occluded predictions get a band widened forward to the hiding
// surface (on by default);
// --occlusion-check also drops occluded pixels. One occluding view is enough here, so
// that the small capture has some.
TEST_F(Pipeline, OcclusionTestWidensBandsAndDropsPixelsOnRequest) {
  const std::string common = "reconstruct --quiet --frames 0:2 --occlusion-min-views 1 --capture " +
                             capture_.string() + " --out ";
  const fs::path both = local_.path() / "occlusion";
  const fs::path none = local_.path() / "occlusion_none";
  ASSERT_EQ(RunCommand(Hair4d(common + both.string() + " --occlusion-check")).exit_code, 0);
  ASSERT_EQ(RunCommand(Hair4d(common + none.string() + " --no-occlusion-widening")).exit_code, 0);
  const nlohmann::json run = nlohmann::json::parse(ReadFile(both / "run.json"));
  const nlohmann::json run_none = nlohmann::json::parse(ReadFile(none / "run.json"));
  EXPECT_TRUE(run["options"]["occlusion_check"].get<bool>());
  EXPECT_FALSE(run_none["options"]["occlusion_widening"].get<bool>());
  for (const std::string frame : {"0", "1"}) {
    const nlohmann::json& view = run["frames"][frame]["views"]["cam0"];
    const std::string name = FrameFileName(std::stoi(frame), ".exr");
    const DepthMapFile depth = ReadDepthMap(both / "depth" / "cam0" / name);
    const DepthMapFile unchecked = ReadDepthMap(both / "unchecked" / "cam0" / name);
    EXPECT_GT(view["occlusion_dropped_pixels"].get<int>(), 0) << view.dump();
    EXPECT_EQ(view["valid_pixels"].get<int>(), cv::countNonZero(depth.depth_m == depth.depth_m));
    EXPECT_EQ(cv::countNonZero(unchecked.depth_m == unchecked.depth_m),
              view["valid_pixels"].get<int>() + view["free_space_dropped_pixels"].get<int>() +
                  view["occlusion_dropped_pixels"].get<int>());
  }
  // Frame 0 has no prediction; on frame 1 the widened pixels keep theirs, with wider bands.
  EXPECT_EQ(run["frames"]["0"]["views"]["cam0"]["occlusion_widened_pixels"].get<int>(), 0);
  const nlohmann::json& view = run["frames"]["1"]["views"]["cam0"];
  const nlohmann::json& view_none = run_none["frames"]["1"]["views"]["cam0"];
  EXPECT_GT(view["occlusion_widened_pixels"].get<int>(), 0);
  EXPECT_EQ(view_none["occlusion_widened_pixels"].get<int>(), 0);
  EXPECT_EQ(view["predicted_pixels"].get<int>(), view_none["predicted_pixels"].get<int>());
  EXPECT_GT(view["mean_band_labels"].get<double>(), view_none["mean_band_labels"].get<double>());
  EXPECT_GT(view["label_work_share"].get<double>(), view_none["label_work_share"].get<double>());
}

TEST_F(Pipeline, VisibilityTestsReportTheirDropsInRunJson) {
  const fs::path out = local_.path() / "visibility";
  const CommandResult r = RunCommand(
      Hair4d("reconstruct --quiet --frames 0:2 --all-references --free-space-min-gap-m 0.04 "
             "--view-support --capture " +
             capture_.string() + " --out " + out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json run = nlohmann::json::parse(ReadFile(out / "run.json"));
  EXPECT_EQ(run["options"]["free_space_min_gap_m"].get<double>(), 0.04) << run["options"].dump();
  for (const std::string frame : {"0", "1"}) {
    EXPECT_TRUE(run["frames"][frame]["seconds"].contains("free_space"));
    for (const std::string cam : {"cam0", "cam1", "cam2", "cam3"}) {
      const nlohmann::json& view = run["frames"][frame]["views"][cam];
      ASSERT_TRUE(view.contains("support_dropped_pixels")) << view.dump();
      ASSERT_TRUE(view.contains("free_space_dropped_pixels")) << view.dump();
      // valid_pixels counts what the file holds.
      const DepthMapFile depth =
          ReadDepthMap(out / "depth" / cam / FrameFileName(std::stoi(frame), ".exr"));
      EXPECT_EQ(view["valid_pixels"].get<int>(), cv::countNonZero(depth.depth_m == depth.depth_m))
          << cam;
    }
  }
}

TEST_F(Pipeline, ResumingWithOtherOptionsIsRefusedAndKeepsTheOutputs) {
  const fs::path out = local_.path() / "o";
  ASSERT_EQ(RunCommand(Hair4d("reconstruct --quiet --frames 0:1 --capture " + capture_.string() +
                              " --out " + out.string()))
                .exit_code,
            0);
  const auto before = Snapshot(out);
  ExpectError(RunCommand(Hair4d("reconstruct --quiet --frames 0:1 --mrf-lambda 0.3 --capture " +
                                capture_.string() + " --out " + out.string())),
              "different options");
  // Label propagation is an option of the run too.
  ExpectError(RunCommand(Hair4d("reconstruct --quiet --frames 0:1 --no-propagation --capture " +
                                capture_.string() + " --out " + out.string())),
              "different options");
  EXPECT_EQ(Snapshot(out), before);
}

TEST_F(Pipeline, MissingMasksFallBackToEstimatedMasks) {
  const fs::path capture = CopyCapture("nomasks");
  fs::remove_all(capture / "masks");
  const fs::path out = local_.path() / "o";
  const CommandResult r = RunCommand(Hair4d("reconstruct --quiet --frames 0:1 --capture " +
                                            capture.string() + " --out " + out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json run = nlohmann::json::parse(ReadFile(out / "run.json"));
  EXPECT_TRUE(run["frames"]["0"]["views"]["cam0"]["mask_estimated"].get<bool>());
  EXPECT_GT(run["frames"]["0"]["views"]["cam0"]["hair_pixels"].get<int>(), 500);
}

TEST_F(Pipeline, UnwritableOutputFolderIsNamed) {
  const fs::path blocker = local_.path() / "a_file";
  WriteFileAtomically(blocker, "not a folder");
  ExpectError(RunCommand(Hair4d("reconstruct --capture " + capture_.string() + " --out " +
                                (blocker / "out").string())),
              (blocker / "out").string());
}

TEST_F(Pipeline, FullDiskFailsCleanlyAndKeepsFinishedFrames) {
  testing::FullDisk disk(local_.path() / "small", 160 * 1024);
  if (!disk.mounted()) GTEST_SKIP() << disk.reason();
  const fs::path out = disk.path() / "recon";
  const CommandResult r = RunCommand(Hair4d("reconstruct --quiet --save-orientation --capture " +
                                            capture_.string() + " --out " + out.string()));
  ExpectError(r, out.string());
  EXPECT_NE(r.output.find("No space left"), std::string::npos) << r.output;
  // Whatever has a final name is complete; no temporary file is left behind.
  for (const auto& e : fs::recursive_directory_iterator(out)) {
    if (!e.is_regular_file()) continue;
    const std::string name = e.path().filename().string();
    EXPECT_EQ(name.find(".tmp-"), std::string::npos) << name;
    if (e.path().extension() == ".exr" &&
        e.path().parent_path().parent_path().filename() == "depth") {
      EXPECT_NO_THROW(ReadDepthMap(e.path())) << e.path();
    }
  }
}

// Starts `command` in the background, waits until `ready` exists, kills it
// with SIGKILL. Returns false if it finished before that.
// Starts `command` in the background, waits until `ready` exists, sends it `signal_number`
// and waits for it to end. Returns false if it finished before that; `status` (when given)
// gets its wait status.
bool SignalWhenExists(const std::string& command, const fs::path& ready, int signal_number,
                      int* status = nullptr) {
  const pid_t pid = fork();
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", ("exec " + command + " >/dev/null 2>&1").c_str(), nullptr);
    _exit(127);
  }
  int local = 0;
  if (status == nullptr) status = &local;
  for (int i = 0; i < 6000; ++i) {
    if (waitpid(pid, status, WNOHANG) == pid) return false;
    if (fs::exists(ready)) {
      kill(pid, signal_number);
      waitpid(pid, status, 0);
      return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  return false;
}

bool KillWhenExists(const std::string& command, const fs::path& ready) {
  return SignalWhenExists(command, ready, SIGKILL);
}

// Ctrl-C: the run finishes the frame in progress, records it, exits with 130 and resumes to
// the same sequence as an uninterrupted run.
TEST_F(Pipeline, InterruptedRunStopsAfterTheFrameInProgressAndResumes) {
  const fs::path whole = local_.path() / "whole", stopped = local_.path() / "stopped";
  ASSERT_EQ(
      RunCommand(Hair4d("run --quiet --capture " + capture_.string() + " --out " + whole.string()))
          .exit_code,
      0);
  const std::string command =
      Hair4d("run --quiet --capture " + capture_.string() + " --out " + stopped.string());
  int status = 0;
  ASSERT_TRUE(SignalWhenExists(command, stopped / "meshes" / "000000.vtp", SIGINT, &status))
      << "the run finished before it could be interrupted";
  ASSERT_TRUE(WIFEXITED(status)) << "Ctrl-C killed the run instead of stopping it";
  EXPECT_EQ(WEXITSTATUS(status), 130);
  const nlohmann::json partial = nlohmann::json::parse(ReadFile(stopped / "run.json"));
  EXPECT_GE(partial["frames"].size(), 1u) << "the frame in progress was not recorded";
  EXPECT_LT(partial["frames"].size(), static_cast<size_t>(kFrames));
  const CommandResult r = RunCommand(command);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (int f = 0; f < kFrames; ++f) {
    const std::string name = "hair_" + FrameFileName(f, ".vtp");
    EXPECT_EQ(ReadPolyData(whole / "sequence" / name).points,
              ReadPolyData(stopped / "sequence" / name).points)
        << name;
  }
}

TEST_F(Pipeline, KilledRunResumesWithoutRedoingFramesAndMatchesAnUninterruptedRun) {
  const fs::path whole = local_.path() / "whole", killed = local_.path() / "killed";
  CommandResult r =
      RunCommand(Hair4d("run --quiet --capture " + capture_.string() + " --out " + whole.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;

  const std::string command =
      Hair4d("run --quiet --capture " + capture_.string() + " --out " + killed.string());
  ASSERT_TRUE(KillWhenExists(command, killed / "meshes" / "000001.vtp"))
      << "the run finished before it could be killed";
  const auto before = Snapshot(killed);
  r = RunCommand(command);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("reconstructed now"), std::string::npos);
  const nlohmann::json run = nlohmann::json::parse(ReadFile(killed / "run.json"));
  EXPECT_EQ(run["frames"].size(), static_cast<size_t>(kFrames));
  // Frame 0 was finished before the kill and is not redone.
  EXPECT_EQ(r.output.find("4 reconstructed now"), std::string::npos) << r.output;
  EXPECT_TRUE(before.count("depth/cam0/000000.exr"));
  // Frames after the first were propagated from the previous depth map on disk.
  EXPECT_TRUE(run["options"]["propagation"].get<bool>());
  EXPECT_FALSE(run["frames"]["0"]["views"]["cam0"]["propagated"].get<bool>());
  for (int f = 1; f < kFrames; ++f) {
    const auto& view = run["frames"][std::to_string(f)]["views"]["cam0"];
    EXPECT_TRUE(view["propagated"].get<bool>()) << f;
    EXPECT_GT(view["predicted_pixels"].get<int>(), 0) << f;
    EXPECT_LT(view["label_work_share"].get<double>(), 1.0) << f;
  }

  // Same outputs as the uninterrupted run.
  for (int f = 0; f < kFrames; ++f) {
    const std::string name = "hair_" + FrameFileName(f, ".vtp");
    const PolyData a = ReadPolyData(whole / "sequence" / name);
    const PolyData b = ReadPolyData(killed / "sequence" / name);
    ASSERT_EQ(a.points.size(), b.points.size()) << name;
    EXPECT_EQ(a.triangles, b.triangles) << name;
    double max_diff = 0;
    for (size_t i = 0; i < a.points.size(); ++i)
      max_diff = std::max(max_diff, (a.points[i] - b.points[i]).norm());
    EXPECT_LT(max_diff, 1e-9) << name;
    const DepthMapFile da = ReadDepthMap(whole / "depth" / "cam0" / FrameFileName(f, ".exr"));
    const DepthMapFile db = ReadDepthMap(killed / "depth" / "cam0" / FrameFileName(f, ".exr"));
    EXPECT_EQ(cv::norm(da.depth_m, db.depth_m, cv::NORM_INF | cv::NORM_RELATIVE) < 1e-6 ||
                  cv::countNonZero((da.depth_m != db.depth_m) & (da.depth_m == da.depth_m)) == 0,
              true)
        << "depth differs in frame " << f;
    const PolyData pa = ReadPolyData(whole / "points" / FrameFileName(f, ".vtp"));
    const PolyData pb = ReadPolyData(killed / "points" / FrameFileName(f, ".vtp"));
    EXPECT_GT(pa.points.size(), 0u) << f;
    EXPECT_EQ(pa.points, pb.points) << "oriented points differ in frame " << f;
    ASSERT_NE(pb.FindArray("direction"), nullptr);
    EXPECT_EQ(pa.FindArray("direction")->values, pb.FindArray("direction")->values) << f;
  }
  // The strands too (the strand pass runs after the frames).
  for (int f = 0; f < kFrames; ++f) {
    const std::string name = "strands_" + FrameFileName(f, ".vtp");
    const PolyData a = ReadPolyData(whole / "strands" / name);
    const PolyData b = ReadPolyData(killed / "strands" / name);
    EXPECT_EQ(a.points, b.points) << name;
    EXPECT_EQ(a.lines, b.lines) << name;
  }
  // The head pose too (a stage of the frame loop): the same file, every frame in it.
  EXPECT_EQ(ReadFile(killed / "head" / "head_pose.json"),
            ReadFile(whole / "head" / "head_pose.json"));
  EXPECT_EQ(nlohmann::json::parse(ReadFile(whole / "head" / "head_pose.json"))["frames"].size(),
            static_cast<size_t>(kFrames));
  // The points' collection lists every frame, those before the kill too.
  const std::vector<PvdEntry> points = ReadPvd(killed / "points" / "points.pvd");
  ASSERT_EQ(points.size(), static_cast<size_t>(kFrames));
  for (int f = 0; f < kFrames; ++f) EXPECT_EQ(points[f].file, FrameFileName(f, ".vtp"));
  for (const auto& e : fs::recursive_directory_iterator(killed)) {
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
  }
}

// Strands: ids and point counts last through the sequence, and a pass stopped after any
// frame (its later files gone, or written but not yet recorded) resumes to the same files.
TEST_F(Pipeline, StrandsKeepTheirIdsAndAStoppedPassResumesToTheSameFiles) {
  const fs::path out = local_.path() / "run";
  // The capture is 160×120: a quarter of the point density the defaults (640×480) expect.
  const std::string radius = " --strand-support-radius-m 0.005";
  CommandResult r = RunCommand(
      Hair4d("run --quiet --capture " + capture_.string() + " --out " + out.string() + radius));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("strands/strands.pvd"), std::string::npos) << r.output;
  // The pass ends with the USD stage (setup.sh installs the library).
  EXPECT_TRUE(fs::exists(out / "strands" / "strands.usd")) << r.output;
  const std::vector<PvdEntry> pvd = ReadPvd(out / "strands" / "strands.pvd");
  ASSERT_EQ(pvd.size(), static_cast<size_t>(kFrames));
  std::vector<PolyData> whole;
  for (int f = 0; f < kFrames; ++f) {
    whole.push_back(ReadPolyData(out / "strands" / ("strands_" + FrameFileName(f, ".vtp"))));
    EXPECT_EQ(pvd[f].file, "strands_" + FrameFileName(f, ".vtp"));
  }
  ASSERT_GT(whole[0].lines.size(), 0u) << "no strands traced";
  // A strand of frame 0 is the same cell, with the same point count, in every frame.
  for (int f = 1; f < kFrames; ++f) {
    ASSERT_GE(whole[f].lines.size(), whole[0].lines.size());
    const PointArray* ids = whole[f].FindCellArray("strand_id");
    ASSERT_NE(ids, nullptr);
    for (size_t c = 0; c < whole[0].lines.size(); ++c) {
      EXPECT_EQ(ids->values[c], whole[0].FindCellArray("strand_id")->values[c]);
      EXPECT_EQ(whole[f].lines[c].size(), whole[0].lines[c].size());
    }
  }
  // Stopped after frame 1: frame 3's file gone, frame 2's written but not recorded.
  fs::remove(out / "strands" / ("strands_" + FrameFileName(3, ".vtp")));
  nlohmann::json journal = nlohmann::json::parse(ReadFile(out / "strands.json"));
  journal["frames"].erase("2");
  journal["frames"].erase("3");
  WriteFileAtomically(out / "strands.json", journal.dump());
  fs::remove(out / "strands" / "strands.usd");
  r = RunCommand(Hair4d("strands --quiet --no-usd --out " + out.string() + radius));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("2 frames written now"), std::string::npos) << r.output;
  for (int f = 0; f < kFrames; ++f) {
    const PolyData again = ReadPolyData(out / "strands" / ("strands_" + FrameFileName(f, ".vtp")));
    EXPECT_EQ(again.points, whole[f].points) << f;
    EXPECT_EQ(again.lines, whole[f].lines) << f;
  }
  EXPECT_EQ(ReadPvd(out / "strands" / "strands.pvd").size(), static_cast<size_t>(kFrames));
  EXPECT_FALSE(fs::exists(out / "strands" / "strands.usd")) << "--no-usd wrote it";
}

// The head pose: one record per frame, the proxy per frame in head.pvd, the same seed gives
// the same file, and a pass stopped after any frame resumes to the same file.
TEST_F(Pipeline, HeadPoseOfAFolderAndAStoppedPassResumesToTheSameFile) {
  const fs::path out = local_.path() / "recon";
  ASSERT_EQ(RunCommand(Hair4d("reconstruct --quiet --capture " + capture_.string() + " --out " +
                              out.string()))
                .exit_code,
            0);
  CommandResult r = RunCommand(Hair4d("head --quiet --out " + out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find(std::to_string(kFrames) + " with a pose"), std::string::npos) << r.output;
  const std::string whole = ReadFile(out / "head" / "head_pose.json");
  const nlohmann::json poses = nlohmann::json::parse(whole);
  EXPECT_EQ(poses["format"], "hair4d_head_pose");
  ASSERT_EQ(poses["frames"].size(), static_cast<size_t>(kFrames));
  EXPECT_EQ(ReadPvd(out / "head" / "head.pvd").size(), static_cast<size_t>(kFrames));
  // Killed in the last frame, after its state and pose were written but before it was
  // recorded, its proxy gone.
  const int last = kFrames - 1;
  fs::remove(out / "head" / ("head_" + FrameFileName(last, ".vtp")));
  nlohmann::json journal = nlohmann::json::parse(ReadFile(out / "head.json"));
  journal["frames"].erase(std::to_string(last));
  WriteFileAtomically(out / "head.json", journal.dump());
  r = RunCommand(Hair4d("head --quiet --out " + out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("1 frames written now"), std::string::npos) << r.output;
  EXPECT_EQ(ReadFile(out / "head" / "head_pose.json"), whole);
  // Again from nothing: the same seed, the same file; sigmas of zero are refused by name.
  fs::remove_all(out / "head");
  fs::remove(out / "head.json");
  ASSERT_EQ(RunCommand(Hair4d("head --quiet --out " + out.string())).exit_code, 0);
  EXPECT_EQ(ReadFile(out / "head" / "head_pose.json"), whole);
  ExpectError(RunCommand(Hair4d("head --out " + out.string() + " --head-position-sigma-m 0")),
              "--head-position-sigma-m");
  // The tracker's head prior reads the poses: every frame after the first uses them.
  r = RunCommand(Hair4d("track --quiet --head-prior --recon " + out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json track = nlohmann::json::parse(ReadFile(out / "track.json"));
  for (int f = 1; f < kFrames; ++f) {
    EXPECT_TRUE(track["frames"][std::to_string(f)].value("head_prior", false)) << "frame " << f;
  }
  // Track follows the head itself; with --no-head-pose the prior reads OUT/head/.
  EXPECT_TRUE(track["frames"]["1"].contains("head")) << track["frames"]["1"].dump();
  // The head anchor pulls the upper hair of every frame after the first (the pose of the
  // first frame sets it up), from the file as well.
  fs::remove_all(out / "sequence");
  fs::remove(out / "track.json");
  r = RunCommand(
      Hair4d("track --quiet --no-head-pose --head-anchor-weight 10 --recon " + out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json anchored = nlohmann::json::parse(ReadFile(out / "track.json"));
  for (int f = 1; f < kFrames; ++f) {
    EXPECT_GT(anchored["frames"][std::to_string(f)].value("head_anchors", 0), 0) << "frame " << f;
  }
  ExpectError(RunCommand(Hair4d("track --head-anchor-weight -1 --recon " + out.string())),
              "--head-anchor-weight");
  fs::remove_all(out / "head");
  fs::remove_all(out / "sequence");
  fs::remove(out / "track.json");
  ExpectError(RunCommand(Hair4d("track --head-prior --no-head-pose --recon " + out.string())),
              "hair4d head");
  // The anchor, on by default, goes without where there is no head pose.
  r = RunCommand(Hair4d("track --quiet --no-head-pose --recon " + out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json unanchored = nlohmann::json::parse(ReadFile(out / "track.json"));
  for (int f = 1; f < kFrames; ++f) {
    EXPECT_EQ(unanchored["frames"][std::to_string(f)].value("head_anchors", -1), 0) << f;
  }
  ExpectError(RunCommand(Hair4d("head --out " + (local_.path() / "nothing").string())), "run.json");
}

TEST_F(Pipeline, StrandsOfAFolderWithoutOrientedPointsIsAClearError) {
  const fs::path out = local_.path() / "recon";
  ASSERT_EQ(RunCommand(Hair4d("reconstruct --quiet --no-directions --frames 0:1 --capture " +
                              capture_.string() + " --out " + out.string()))
                .exit_code,
            0);
  ExpectError(RunCommand(Hair4d("strands --out " + out.string())), "no oriented points");
  ExpectError(RunCommand(Hair4d("strands --out " + (local_.path() / "nothing").string())),
              "run.json");
}

TEST_F(Pipeline, ImageTrackAnchorMovesOnlyWhenItStopsReTracking) {
  const fs::path out = local_.path() / "recon";
  ASSERT_EQ(RunCommand(Hair4d("reconstruct --quiet --capture " + capture_.string() + " --out " +
                              out.string()))
                .exit_code,
            0);
  for (const double refresh : {0.0, 1.0}) {
    fs::remove_all(out / "sequence");
    fs::remove(out / "track.json");
    std::ostringstream args;
    args << "track --quiet --recon " << out.string() << " --anchor-refresh " << refresh;
    const CommandResult r = RunCommand(Hair4d(args.str()));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const nlohmann::json report = nlohmann::json::parse(ReadFile(out / "track.json"));
    // The rule: the anchor moves to frame f − 1 when fewer than `refresh` of
    // frame f − 1's rays re-tracked from the anchor; frame 0 anchors first.
    int expected_anchor = 0;
    for (int f = 1; f < kFrames; ++f) {
      const auto& tracks = report["frames"][std::to_string(f)]["image_tracks"];
      ASSERT_TRUE(tracks.is_object()) << "frame " << f << ": " << report.dump();
      EXPECT_EQ(tracks["anchor_frame"].get<int>(), expected_anchor)
          << "refresh " << refresh << ", frame " << f;
      EXPECT_GT(tracks["rays"].get<int>(), 0) << "frame " << f;
      if (tracks["anchored"].get<int>() < refresh * tracks["rays"].get<int>()) expected_anchor = f;
    }
    if (refresh == 0.0) {
      EXPECT_EQ(expected_anchor, 0);
    }
  }
}

TEST_F(Pipeline, TrackWithoutTheCaptureImagesWarnsAndFitsTheDepthOnly) {
  const fs::path capture = CopyCapture("capture");
  const fs::path out = local_.path() / "recon";
  ASSERT_EQ(RunCommand(Hair4d("reconstruct --quiet --capture " + capture.string() + " --out " +
                              out.string()))
                .exit_code,
            0);
  fs::remove_all(capture / "cam2");  // the images are gone, rig.json is still there
  const CommandResult r = RunCommand(Hair4d("track --quiet --recon " + out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("no image tracks"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("cam2"), std::string::npos) << r.output;
  const nlohmann::json report = nlohmann::json::parse(ReadFile(out / "track.json"));
  ASSERT_FALSE(report["warnings"].empty());
  EXPECT_NE(report["warnings"][0].get<std::string>().find("no image tracks"), std::string::npos);
  EXPECT_FALSE(report["frames"]["1"].contains("image_tracks"));
  EXPECT_EQ(ReadPvd(out / "sequence" / "hair.pvd").size(), static_cast<size_t>(kFrames));
}

TEST_F(Pipeline, TemplateComesFromTheFirstReferenceViewUnlessAllViewsAreAsked) {
  const fs::path out = local_.path() / "recon";
  ASSERT_EQ(RunCommand(Hair4d("reconstruct --quiet --all-references --frames 0:3 --capture " +
                              capture_.string() + " --out " + out.string()))
                .exit_code,
            0);
  const PolyData union_mesh = ReadPolyData(out / "meshes" / "000000.vtp");
  auto template_vertices = [&](const std::string& flags) {
    fs::remove_all(out / "sequence");
    fs::remove(out / "track.json");
    const CommandResult r = RunCommand(Hair4d("track --quiet --recon " + out.string() + flags));
    EXPECT_EQ(r.exit_code, 0) << r.output;
    const std::vector<PvdEntry> pvd = ReadPvd(out / "sequence" / "hair.pvd");
    EXPECT_EQ(pvd.size(), 3u);
    return pvd.empty() ? size_t{0} : ReadPolyData(out / "sequence" / pvd[0].file).points.size();
  };
  const size_t one = template_vertices("");
  const size_t all = template_vertices(" --template-all-views");
  EXPECT_GT(one, 50u);
  // The union holds the other three views' surfaces as well.
  EXPECT_GT(all, one * 3 / 2) << "union mesh " << union_mesh.points.size() << " points";
}

TEST_F(Pipeline, TrackingStateOfAnOlderVersionIsRefusedAndKept) {
  const fs::path out = local_.path() / "recon";
  ASSERT_EQ(RunCommand(Hair4d("reconstruct --quiet --frames 0:3 --capture " + capture_.string() +
                              " --out " + out.string()))
                .exit_code,
            0);
  ASSERT_EQ(RunCommand(Hair4d("track --quiet --recon " + out.string())).exit_code, 0);
  // Rewrite the state's magic to the one written before the anchor frame existed.
  const fs::path state = out / "sequence" / "tracker_state.bin";
  std::string bytes = ReadFile(state);
  ASSERT_GE(bytes.size(), 4u);
  const uint32_t old_magic = 0x48345357;  // "WS4H"
  std::memcpy(bytes.data(), &old_magic, sizeof(old_magic));
  std::ofstream(state, std::ios::binary | std::ios::trunc)
      .write(bytes.data(), static_cast<long>(bytes.size()));
  const auto before = Snapshot(out / "sequence");
  const CommandResult r = RunCommand(Hair4d("track --quiet --recon " + out.string()));
  ExpectError(r, "tracker_state.bin");
  EXPECT_NE(r.output.find("older hair4d"), std::string::npos) << r.output;
  EXPECT_EQ(Snapshot(out / "sequence"), before) << "the refused state or the sequence changed";
}

TEST_F(Pipeline, SequenceTopologyIsConstantWithinASegment) {
  const fs::path out = local_.path() / "o";
  ASSERT_EQ(
      RunCommand(Hair4d("run --quiet --capture " + capture_.string() + " --out " + out.string()))
          .exit_code,
      0);
  const auto pvd = ReadPvd(out / "sequence" / "hair.pvd");
  ASSERT_FALSE(pvd.empty());
  PolyData previous;
  double previous_segment = -1;
  for (const PvdEntry& e : pvd) {
    const PolyData now = ReadPolyData(out / "sequence" / e.file);
    double segment = -1;
    for (const auto& [name, value] : now.field_values) {
      if (name == "segment") segment = value;
    }
    if (segment == previous_segment) {
      EXPECT_EQ(now.triangles, previous.triangles) << e.file;
      EXPECT_EQ(now.FindArray("vertex_id")->values, previous.FindArray("vertex_id")->values);
    }
    previous = now;
    previous_segment = segment;
  }
}

}  // namespace
}  // namespace hair4d
