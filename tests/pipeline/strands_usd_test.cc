#include "pipeline/strands_usd.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "core/io/rig_json.h"
#include "core/util/error.h"
#include "core/util/file_util.h"
#include "core/util/subprocess.h"
#include "pipeline/output_folder.h"
#include "pipeline/python_env.h"
#include "tests/support/temp_dir.h"
#include "tests/support/thrown.h"

namespace hair4d {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::TempDir;
using testing::Thrown;

constexpr double kFrameRate_hz = 100;
constexpr int kFrames = 5;
constexpr int kBornFrame = 2;      // strand 3 first appears here
constexpr int kInactiveFrame = 3;  // strand 1 is inactive from here on
constexpr float kWidth_m = 1e-4f;

// Strand `id` at rest: `n` points along a wavy line below a root on the head.
std::vector<Eigen::Vector3f> RestPoints(int id, int n) {
  std::vector<Eigen::Vector3f> points;
  for (int k = 0; k < n; ++k) {
    points.emplace_back(0.02f * static_cast<float>(id) - 0.03f,
                        0.1f - 0.01f * static_cast<float>(k),
                        0.05f + 0.002f * std::sin(static_cast<float>(k)));
  }
  return points;
}

// The head's rigid motion at frame f: a turn about y by 0.05 f rad and a shift of 1 mm per
// frame along x.
Eigen::Vector3f Moved(const Eigen::Vector3f& p, int frame) {
  const Eigen::AngleAxisf turn(0.05f * static_cast<float>(frame), Eigen::Vector3f::UnitY());
  return turn * p + Eigen::Vector3f(0.001f * static_cast<float>(frame), 0, 0);
}

Strand MakeStrand(int id, int n, int frame, bool active) {
  Strand strand;
  strand.id = id;
  strand.active = active;
  for (const Eigen::Vector3f& p : RestPoints(id, n)) strand.points.push_back(Moved(p, frame));
  strand.directions = PolylineTangents(strand.points);
  strand.confidence.assign(strand.points.size(), 0.5f);
  strand.velocity.assign(strand.points.size(), Eigen::Vector3f::Zero());
  return strand;
}

// Strands 0, 1, 2 (4, 5, 6 points) in every frame; strand 3 (3 points) from kBornFrame;
// strand 1 inactive from kInactiveFrame.
StrandSet SequenceFrame(int frame) {
  StrandSet set;
  set.frame = frame;
  set.time_s = frame / kFrameRate_hz;
  set.strands = {MakeStrand(0, 4, frame, true), MakeStrand(1, 5, frame, frame < kInactiveFrame),
                 MakeStrand(2, 6, frame, true)};
  if (frame >= kBornFrame) set.strands.push_back(MakeStrand(3, 3, frame, true));
  set.next_id = frame >= kBornFrame ? 4 : 3;
  return set;
}

Rig TestRig() {
  Rig rig;
  rig.frame_rate_hz = kFrameRate_hz;
  rig.cameras = {LookAtCamera("cam0", 16, 12, 20, {0, 0, 0.8}, {0, 0, 0}, {0, 1, 0})};
  return rig;
}

void WriteSequence(const OutputFolder& folder, int first_frame, int frames) {
  for (int f = first_frame; f < first_frame + frames; ++f) folder.WriteStrands(SequenceFrame(f));
}

// OUT/run.json naming a capture whose rig.json says kFrameRate_hz, as `hair4d run` leaves it.
void WriteRunJson(const fs::path& out, const fs::path& capture) {
  fs::create_directories(capture);
  WriteRigJson(TestRig(), capture / "rig.json");
  WriteFileAtomically(out / "run.json", json{{"options", {{"capture", capture.string()}}}}.dump());
}

// The stage as tests/pipeline/read_strands_usd.py reads it with the venv's Python.
json ReadBack(const fs::path& usd) {
  const ProcessResult result =
      RunProcess({FindPython(""), SourcePath("tests/pipeline/read_strands_usd.py"), usd.string()});
  EXPECT_EQ(result.exit_code, 0) << result.output;
  return json::parse(result.output);
}

Eigen::Vector3f PointOf(const json& points, int index) {
  return {points[index][0].get<float>(), points[index][1].get<float>(),
          points[index][2].get<float>()};
}

std::string ListOfFiles(const fs::path& dir) {
  std::string names;
  for (const auto& entry : fs::directory_iterator(dir))
    names += entry.path().filename().string() + " ";
  return names;
}

// The venv of scripts/setup.sh must be there: the export tests fail without it.
class StrandsUsd : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(UsdExporterAvailable())
        << FindPython("") << " cannot import pxr; scripts/setup.sh makes the environment";
  }
};

TEST_F(StrandsUsd, SequenceReadsBackWithConstantTopologyAndExactPoints) {
  TempDir dir;
  const fs::path out = dir / "out";
  const OutputFolder folder(out, TestRig());
  WriteSequence(folder, 0, kFrames);
  WriteRunJson(out, dir / "capture");

  const UsdExportReport report = ExportStrandsUsd(out, UsdExportOptions{});
  EXPECT_EQ(report.usd, folder.StrandsUsdPath());
  EXPECT_EQ(report.frames, kFrames);
  EXPECT_EQ(report.strands, 4);
  EXPECT_EQ(report.frame_rate_hz, kFrameRate_hz);

  const json usd = ReadBack(report.usd);
  EXPECT_TRUE(usd["crate"].get<bool>());
  EXPECT_EQ(usd["up_axis"], "Y");
  EXPECT_EQ(usd["meters_per_unit"], 1.0);
  EXPECT_EQ(usd["time_codes_per_second"], kFrameRate_hz);
  EXPECT_EQ(usd["frames_per_second"], kFrameRate_hz);
  EXPECT_EQ(usd["start_time_code"], 0.0);
  EXPECT_EQ(usd["end_time_code"], kFrames - 1.0);
  EXPECT_EQ(usd["default_prim"], "/Hair");
  EXPECT_EQ(usd["type"], "linear");
  // Constant topology: one value, not time-sampled; ids ascending, constant too.
  EXPECT_EQ(usd["curve_vertex_counts"], json({{"default", {4, 5, 6, 3}}}));
  EXPECT_EQ(usd["strand_id"], json({{"default", {0, 1, 2, 3}}}));
  EXPECT_EQ(usd["strand_id_interpolation"], "uniform");
  EXPECT_EQ(usd["active_interpolation"], "uniform");
  EXPECT_EQ(usd["points_frames"], json({0, 1, 2, 3, 4}));

  const int strand3_first_point = 4 + 5 + 6;
  for (int f = 0; f < kFrames; ++f) {
    SCOPED_TRACE("frame " + std::to_string(f));
    const std::string t = std::to_string(f);
    const json& points = usd["points"][t];
    ASSERT_EQ(points.size(), 18u);
    // Float32 exact: the points hair4d wrote, strand 0's first and strand 2's last.
    EXPECT_EQ(PointOf(points, 0), Moved(RestPoints(0, 4)[0], f));
    EXPECT_EQ(PointOf(points, 14), Moved(RestPoints(2, 6)[5], f));
    // Strand 3 before its birth: its first frame's points.
    EXPECT_EQ(PointOf(points, strand3_first_point + 1),
              Moved(RestPoints(3, 3)[1], std::max(f, kBornFrame)));
    // Widths per point, time-sampled because strand 3 is hidden (width 0) before its birth.
    const json& widths = usd["widths"][t];
    ASSERT_EQ(widths.size(), 18u);
    EXPECT_EQ(widths[0].get<float>(), kWidth_m);
    EXPECT_EQ(widths[strand3_first_point].get<float>(), f < kBornFrame ? 0.0f : kWidth_m);
    const json active = {1, f < kInactiveFrame ? 1 : 0, 1, f < kBornFrame ? 0 : 1};
    EXPECT_EQ(usd["active"][t], active);
    EXPECT_EQ(usd["time_s"][t].get<double>(), f / kFrameRate_hz);
  }
  EXPECT_EQ(usd["widths_interpolation"], "vertex");
  EXPECT_EQ(ListOfFiles(out / "strands").find(".tmp-"), std::string::npos);
}

TEST_F(StrandsUsd, StrandsInEveryFrameHaveOneConstantWidthAndTheFramesTimeCodes) {
  TempDir dir;
  const OutputFolder folder(dir.path(), TestRig());
  for (int f = 10; f < 13; ++f) {
    StrandSet set = SequenceFrame(f);
    set.strands.pop_back();  // strand 3: in no frame
    set.next_id = 3;
    folder.WriteStrands(set);
  }
  UsdExportOptions options;
  options.frame_rate_hz = 50;
  options.width_m = 2e-4;
  ExportStrandsUsd(dir.path(), options);

  const json usd = ReadBack(folder.StrandsUsdPath());
  EXPECT_EQ(usd["time_codes_per_second"], 50.0);
  EXPECT_EQ(usd["start_time_code"], 10.0);
  EXPECT_EQ(usd["end_time_code"], 12.0);
  EXPECT_EQ(usd["widths_interpolation"], "constant");
  EXPECT_EQ(usd["widths"], json({{"default", {2e-4f}}}));
  EXPECT_EQ(PointOf(usd["points"]["12"], 0), Moved(RestPoints(0, 4)[0], 12));
}

TEST_F(StrandsUsd, WorldUpMinusYTurnsTheRootAboutX) {
  TempDir dir;
  const OutputFolder folder(dir.path(), TestRig());
  WriteSequence(folder, 0, 2);
  UsdExportOptions options;
  options.frame_rate_hz = kFrameRate_hz;
  options.world_up = WorldUp::kMinusY;
  ExportStrandsUsd(dir.path(), options);

  const json usd = ReadBack(folder.StrandsUsdPath());
  const json& m = usd["root_transform"];
  EXPECT_EQ(m[0][0], 1.0);
  EXPECT_NEAR(m[1][1].get<double>(), -1.0, 1e-12);
  EXPECT_NEAR(m[2][2].get<double>(), -1.0, 1e-12);
  // The points stay in the world frame; the root's turn stands them up.
  EXPECT_EQ(PointOf(usd["points"]["1"], 0), Moved(RestPoints(0, 4)[0], 1));
}

TEST_F(StrandsUsd, ReplacesAnEarlierExport) {
  TempDir dir;
  const OutputFolder folder(dir.path(), TestRig());
  WriteSequence(folder, 0, 2);
  UsdExportOptions options;
  options.frame_rate_hz = kFrameRate_hz;
  ExportStrandsUsd(dir.path(), options);
  folder.WriteStrands(SequenceFrame(2));
  ExportStrandsUsd(dir.path(), options);
  EXPECT_EQ(ReadBack(folder.StrandsUsdPath())["end_time_code"], 2.0);
}

TEST(StrandsUsdErrors, FolderWithoutStrandsNamesTheMissingFolder) {
  TempDir dir;
  EXPECT_EQ(Thrown<IoError>([&] { ExportStrandsUsd(dir.path(), UsdExportOptions{}); }),
            (dir / "strands").string() +
                ": missing: there are no strands to export (strands_NNNNNN.vtp files)");
  fs::create_directories(dir / "strands");
  EXPECT_EQ(Thrown<IoError>([&] { ExportStrandsUsd(dir.path(), UsdExportOptions{}); }),
            (dir / "strands").string() + ": holds no strands_NNNNNN.vtp files");
}

TEST(StrandsUsdErrors, WithoutRateOrRunJsonNamesRunJson) {
  TempDir dir;
  WriteSequence(OutputFolder(dir.path(), TestRig()), 0, 2);
  EXPECT_EQ(Thrown<IoError>([&] { ExportStrandsUsd(dir.path(), UsdExportOptions{}); }),
            (dir / "run.json").string() +
                ": missing, and the frame rate comes from the capture it names; pass the rate "
                "(--frame-rate-hz)");
}

TEST(StrandsUsdErrors, OptionsOutOfRangeNameTheField) {
  UsdExportOptions options;
  options.width_m = 0;
  EXPECT_EQ(Thrown<OptionsError>([&] { options.Validate(); }),
            "UsdExportOptions.width_m: value 0 violates rule: in (0, 0.01] metres");
  options = UsdExportOptions{};
  options.frame_rate_hz = -1;
  EXPECT_EQ(Thrown<OptionsError>([&] { options.Validate(); }),
            "UsdExportOptions.frame_rate_hz: value -1 violates rule: > 0, or 0 for the rig's");
}

// The line scripts/requirements.txt pins usd-core with, read here independently.
std::string PinnedUsdCore() {
  std::istringstream lines(ReadFile(SourcePath("scripts/requirements.txt")));
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("usd-core==", 0) == 0) return line;
  }
  return "(no pin in scripts/requirements.txt)";
}

TEST(StrandsUsdErrors, PythonWithoutPxrSaysHowToInstallIt) {
  TempDir dir;
  WriteSequence(OutputFolder(dir.path(), TestRig()), 0, 2);
  // A fresh venv without pip or site packages: pxr cannot be there.
  const fs::path venv = dir / "no-pxr";
  const std::string base = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  ASSERT_EQ(RunProcess({base, "-m", "venv", "--without-pip", venv.string()}).exit_code, 0);
  UsdExportOptions options;
  options.frame_rate_hz = kFrameRate_hz;
  options.python = (venv / "bin" / "python3").string();
  EXPECT_FALSE(UsdExporterAvailable(options));
  EXPECT_EQ(Thrown<IoError>([&] { ExportStrandsUsd(dir.path(), options); }),
            options.python +
                ": cannot import pxr.UsdGeom (Python package usd-core); install it with "
                "scripts/setup.sh, or " +
                options.python + " -m pip install " + PinnedUsdCore());
  EXPECT_FALSE(fs::exists(OutputFolder(dir.path(), TestRig()).StrandsUsdPath()));
}

TEST(StrandsUsdErrors, PythonThatDoesNotRunIsNamed) {
  TempDir dir;
  WriteSequence(OutputFolder(dir.path(), TestRig()), 0, 2);
  UsdExportOptions options;
  options.frame_rate_hz = kFrameRate_hz;
  options.python = (dir / "no-such-python").string();
  EXPECT_FALSE(UsdExporterAvailable(options));
  EXPECT_EQ(Thrown<IoError>([&] { ExportStrandsUsd(dir.path(), options); }),
            options.python + ": cannot run: No such file or directory");
}

TEST_F(StrandsUsd, StrandWhosePointCountChangesNamesFileFrameAndId) {
  TempDir dir;
  const OutputFolder folder(dir.path(), TestRig());
  WriteSequence(folder, 0, 3);
  StrandSet changed = SequenceFrame(3);
  changed.strands[2] = MakeStrand(2, 7, 3, true);  // strand 2 had 6 points
  folder.WriteStrands(changed);
  UsdExportOptions options;
  options.frame_rate_hz = kFrameRate_hz;
  EXPECT_EQ(Thrown<FormatError>([&] { ExportStrandsUsd(dir.path(), options); }),
            folder.StrandsPath(3).string() +
                ": frame 3: strand 2 has 7 points, but 6 in frame 0 (a strand keeps its point "
                "count through the sequence)");
  EXPECT_FALSE(fs::exists(folder.StrandsUsdPath()));
  EXPECT_EQ(ListOfFiles(dir / "strands").find(".tmp-"), std::string::npos);
}

TEST_F(StrandsUsd, BadStrandsFileIsNamed) {
  TempDir dir;
  const OutputFolder folder(dir.path(), TestRig());
  WriteSequence(folder, 0, 2);
  WriteFileAtomically(folder.StrandsPath(1), "not a vtp file");
  UsdExportOptions options;
  options.frame_rate_hz = kFrameRate_hz;
  const std::string message = Thrown<Error>([&] { ExportStrandsUsd(dir.path(), options); });
  EXPECT_EQ(message.rfind(folder.StrandsPath(1).string() + ": ", 0), 0u) << message;
  EXPECT_FALSE(fs::exists(folder.StrandsUsdPath()));
}

// The script checks the stream itself, for any producer: a point count that changes.
TEST_F(StrandsUsd, ScriptRefusesAStreamWhosePointCountChanges) {
  TempDir dir;
  StrandSet second = SequenceFrame(1);
  second.strands[1] = MakeStrand(1, 2, 1, true);  // strand 1 had 5 points
  const std::string stream = StrandsStreamHeader(kFrameRate_hz, 2) +
                             StrandsStreamFrame(SequenceFrame(0)) + StrandsStreamFrame(second);
  const ProcessResult result =
      RunProcess({FindPython(""), SourcePath("scripts/strands_usd.py").string(), "--out",
                  (dir / "s.usd").string()},
                 [&](ProcessInput& input) { input.Write(stream); });
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_EQ(result.output,
            "error: stdin: frame 1: strand 1 has 2 points, 5 in frame 0 (a strand keeps its "
            "point count)\n");
  EXPECT_FALSE(fs::exists(dir / "s.usd"));
}

TEST_F(StrandsUsd, ScriptRefusesATruncatedStream) {
  TempDir dir;
  std::string stream = StrandsStreamHeader(kFrameRate_hz, 2) +
                       StrandsStreamFrame(SequenceFrame(0)) + StrandsStreamFrame(SequenceFrame(1));
  stream.resize(stream.size() - 5);
  const ProcessResult result =
      RunProcess({FindPython(""), SourcePath("scripts/strands_usd.py").string(), "--out",
                  (dir / "s.usd").string()},
                 [&](ProcessInput& input) { input.Write(stream); });
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_EQ(result.output,
            "error: stdin: frame 1: the stream ends after 175 of its 180 point bytes\n");
  EXPECT_FALSE(fs::exists(dir / "s.usd"));
}

TEST(StrandsStream, FrameIsAJsonLineThenLittleEndianFloat32Points) {
  StrandSet set;
  set.frame = 7;
  set.time_s = 0.07;
  set.next_id = 10;
  set.strands = {MakeStrand(9, 2, 0, false)};
  set.strands[0].points = {{1.0f, -2.0f, 0.5f}, {0.0f, 0.0f, 0.25f}};
  const std::string bytes = StrandsStreamFrame(set);
  const size_t newline = bytes.find('\n');
  ASSERT_NE(newline, std::string::npos);
  EXPECT_EQ(json::parse(bytes.substr(0, newline)),
            json::parse(R"({"frame":7,"time_s":0.07,"ids":[9],"active":[0],"counts":[2]})"));
  const std::string points = bytes.substr(newline + 1);
  ASSERT_EQ(points.size(), 24u);
  // 1.0f = 0x3f800000, -2.0f = 0xc0000000, little-endian.
  EXPECT_EQ(points.substr(0, 8), std::string("\x00\x00\x80\x3f\x00\x00\x00\xc0", 8));
  EXPECT_EQ(
      json::parse(StrandsStreamHeader(100, 3)),
      json::parse(R"({"format":"hair4d-strands","version":1,"frame_rate_hz":100,"frames":3})"));
}

}  // namespace
}  // namespace hair4d
