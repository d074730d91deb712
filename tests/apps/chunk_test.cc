// `hair4d info`, `template`, `run --template` over chunks of a take and `merge`, end to end on
// a small synthetic capture: chunks share the template's topology and ids, the merged folder
// plays every frame and is scored with its chunk boundaries, and every refusal of the merge
// and of the template names the folder or file.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/io/vtk_polydata.h"
#include "core/util/file_util.h"
#include "tests/support/temp_dir.h"

namespace hair4d {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::CommandResult;
using testing::RunCommand;

constexpr int kFrames = 6;

using testing::Hair4d;

using testing::ExpectError;

json ReadJson(const fs::path& path) { return json::parse(ReadFile(path)); }

// One capture, its template and chunks 0:3 and 3:6, made once for the suite.
class Chunks : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir();
    Check(Hair4d("synth --preset demo --width 160 --height 120 --strands 1500 --quiet --frames " +
                 std::to_string(kFrames) + " --out " + Capture().string()));
    Check(Hair4d("template --quiet --capture " + Capture().string() + " --out " +
                 Template().string()));
    for (const char* range : {"0:3", "3:6"}) Check(RunChunk(range, Template()));
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static void Check(const std::string& command) {
    const CommandResult r = RunCommand(command);
    ASSERT_EQ(r.exit_code, 0) << command << "\n" << r.output;
  }
  static fs::path Capture() { return dir_->path() / "capture"; }
  static fs::path Template() { return dir_->path() / "template.vtp"; }
  static fs::path Chunk(const std::string& range, const std::string& tag = "") {
    return dir_->path() / ("chunk_" + range.substr(0, range.find(':')) + "_" +
                           range.substr(range.find(':') + 1) + tag);
  }
  static std::string RunChunk(const std::string& range, const fs::path& templ,
                              const std::string& tag = "") {
    return Hair4d("run --quiet --no-strands --capture " + Capture().string() + " --frames " +
                  range + (templ.empty() ? "" : " --template " + templ.string()) + " --out " +
                  Chunk(range, tag).string());
  }
  static std::string Merge(const fs::path& out, const std::vector<fs::path>& chunks,
                           const std::string& flags = "") {
    std::string command = "merge --quiet " + flags + " --out " + out.string();
    for (const fs::path& c : chunks) command += " " + c.string();
    return Hair4d(command);
  }

  static testing::TempDir* dir_;
  testing::TempDir local_;
};

testing::TempDir* Chunks::dir_ = nullptr;

TEST_F(Chunks, InfoPrintsTheCapturesFramesAndCameras) {
  const CommandResult r = RunCommand(Hair4d("info --capture " + Capture().string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json info = json::parse(r.output);
  EXPECT_EQ(info["frames"], kFrames);
  EXPECT_EQ(info["cameras"].size(), 4u);
  EXPECT_EQ(info["width"], 160);
  EXPECT_EQ(info["frame_rate_hz"], 100.0);
  EXPECT_TRUE(info["groundtruth"].get<bool>());
  ExpectError(RunCommand(Hair4d("info --capture " + (local_.path() / "nothing").string())),
              "nothing");
}

TEST_F(Chunks, ChunksShareTheTemplatesTopologyAndIds) {
  const PolyData templ = ReadPolyData(Template());
  ASSERT_GT(templ.points.size(), 100u);
  for (const auto& [range, first] : {std::pair<std::string, int>{"0:3", 0}, {"3:6", 3}}) {
    const json run = ReadJson(Chunk(range) / "run.json");
    EXPECT_EQ(run["options"]["template"]["file"], fs::absolute(Template()).string());
    EXPECT_EQ(run["frames"][std::to_string(first)]["track"]["key_frame_reason"],
              "given template registered");
    for (int f = first; f < first + 3; ++f) {
      const PolyData mesh =
          ReadPolyData(Chunk(range) / "sequence" / ("hair_" + FrameFileName(f, ".vtp")));
      EXPECT_EQ(mesh.points.size(), templ.points.size()) << range << " frame " << f;
      EXPECT_EQ(mesh.triangles, templ.triangles) << range << " frame " << f;
      EXPECT_EQ(mesh.FindArray("vertex_id")->values, templ.FindArray("vertex_id")->values);
    }
  }
  // The mid-sequence chunk was registered, not copied: its first frame is not the template.
  const PolyData mid = ReadPolyData(Chunk("3:6") / "sequence" / "hair_000003.vtp");
  double moved = 0;
  for (size_t v = 0; v < mid.points.size(); ++v) moved += (mid.points[v] - templ.points[v]).norm();
  EXPECT_GT(moved / mid.points.size(), 1e-4);
  // It lands where tracking from frame 0 puts each vertex: the image tracks of the template's
  // vertices from its frame guide the registration (without them: 2.1 mm at this size).
  const fs::path whole = local_.path() / "whole";
  Check(Hair4d("run --quiet --no-strands --capture " + Capture().string() + " --template " +
               Template().string() + " --out " + whole.string()));
  const PolyData tracked = ReadPolyData(whole / "sequence" / "hair_000003.vtp");
  std::vector<double> apart;
  for (size_t v = 0; v < mid.points.size(); ++v) {
    apart.push_back((mid.points[v] - tracked.points[v]).norm());
  }
  std::nth_element(apart.begin(), apart.begin() + apart.size() / 2, apart.end());
  EXPECT_LT(apart[apart.size() / 2], 1e-3);
}

TEST_F(Chunks, MergePlaysEveryFrameAndEvalMeasuresTheBoundary) {
  const fs::path take = local_.path() / "take";
  // Given in reverse order: the merge sorts them by frame.
  CommandResult r = RunCommand(Merge(take, {Chunk("3:6"), Chunk("0:3")}));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::vector<PvdEntry> entries = ReadPvd(take / "sequence" / "hair.pvd");
  ASSERT_EQ(entries.size(), static_cast<size_t>(kFrames));
  const PolyData first = ReadPolyData(take / "sequence" / entries[0].file);
  for (int f = 0; f < kFrames; ++f) {
    EXPECT_NEAR(entries[f].time_s, f / 100.0, 1e-12);
    const PolyData mesh = ReadPolyData(take / "sequence" / entries[f].file);
    EXPECT_EQ(mesh.triangles, first.triangles) << f;
    EXPECT_TRUE(fs::exists(take / "depth" / "cam0" / FrameFileName(f, ".exr"))) << f;
    EXPECT_TRUE(fs::exists(take / "points" / FrameFileName(f, ".vtp"))) << f;
  }
  EXPECT_EQ(ReadPvd(take / "points" / "points.pvd").size(), static_cast<size_t>(kFrames));
  // The per-frame files are links to the chunks' (no copy), but for the first frame of the
  // second chunk, whose velocity the merge measured from frame 2.
  EXPECT_TRUE(fs::equivalent(take / "depth" / "cam0" / "000004.exr",
                             Chunk("3:6") / "depth" / "cam0" / "000004.exr"));
  const PolyData before = ReadPolyData(take / "sequence" / "hair_000002.vtp");
  const PolyData after = ReadPolyData(take / "sequence" / "hair_000003.vtp");
  const PointArray* velocity = after.FindArray("velocity");
  ASSERT_NE(velocity, nullptr);
  EXPECT_NEAR(velocity->values[0], (after.points[0].x() - before.points[0].x()) * 100, 1e-3);
  EXPECT_NE(
      ReadPolyData(Chunk("3:6") / "sequence" / "hair_000003.vtp").FindArray("velocity")->values[0],
      velocity->values[0]);

  const json run = ReadJson(take / "run.json");
  EXPECT_EQ(run["command"], "merge");
  ASSERT_EQ(run["chunks"].size(), 2u);
  EXPECT_EQ(run["chunks"][0]["first_frame"], 0);
  EXPECT_EQ(run["chunks"][0]["end_frame"], 3);
  EXPECT_EQ(run["chunks"][1]["first_frame"], 3);
  EXPECT_EQ(run["frames"].size(), static_cast<size_t>(kFrames));

  // A second merge over the same chunks writes the same folder.
  r = RunCommand(Merge(take, {Chunk("0:3"), Chunk("3:6")}));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(ReadPvd(take / "sequence" / "hair.pvd").size(), static_cast<size_t>(kFrames));

  r = RunCommand(Hair4d("eval --quiet --sequence-only --capture " + Capture().string() + " --out " +
                        take.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json sequence = ReadJson(take / "eval.json")["sequence"];
  EXPECT_TRUE(sequence["topology_constant"].get<bool>());
  ASSERT_EQ(sequence["chunk_boundaries"].size(), 1u) << sequence.dump(1);
  const json boundary = sequence["chunk_boundaries"][0];
  EXPECT_EQ(boundary["frame"], 3);
  EXPECT_GT(boundary["jump_median_mm"].get<double>(), 0);
  EXPECT_GT(boundary["frame_motion_median_mm"].get<double>(), 0);
  EXPECT_NEAR(
      boundary["ratio"].get<double>(),
      boundary["jump_median_mm"].get<double>() / boundary["frame_motion_median_mm"].get<double>(),
      1e-9);
  EXPECT_NE(r.output.find("chunk seam at frame 3"), std::string::npos) << r.output;
}

TEST_F(Chunks, OverlappingChunksAreBlendedAcrossTheSeam) {
  const fs::path take = local_.path() / "take";
  Check(RunChunk("1:6", Template()));  // starts 2 frames before chunk 0:3 ends
  ExpectError(RunCommand(Merge(take, {Chunk("0:3"), Chunk("1:6")})),
              "chunks overlap by 2 frames: both hold frames 1:3");
  ExpectError(RunCommand(Merge(take, {Chunk("0:3"), Chunk("1:6")}, "--overlap-frames 1")),
              "--overlap-frames 1 expects 1");
  const CommandResult r =
      RunCommand(Merge(take, {Chunk("0:3"), Chunk("1:6")}, "--overlap-frames 2"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ASSERT_EQ(ReadPvd(take / "sequence" / "hair.pvd").size(), static_cast<size_t>(kFrames));
  // Frames 1 and 2 move from the first chunk's meshes to the second's: weights 1/3, 2/3.
  for (int f : {1, 2}) {
    const std::string name = "hair_" + FrameFileName(f, ".vtp");
    const PolyData a = ReadPolyData(Chunk("0:3") / "sequence" / name);
    const PolyData b = ReadPolyData(Chunk("1:6") / "sequence" / name);
    const PolyData m = ReadPolyData(take / "sequence" / name);
    const double t = f / 3.0;
    for (size_t v = 0; v < m.points.size(); v += 97) {
      EXPECT_LT((m.points[v] - ((1 - t) * a.points[v] + t * b.points[v])).norm(), 1e-6) << f;
    }
  }
  // The other files of the overlap frames are the first chunk's.
  EXPECT_TRUE(fs::equivalent(take / "depth" / "cam0" / "000002.exr",
                             Chunk("0:3") / "depth" / "cam0" / "000002.exr"));
  EXPECT_TRUE(fs::equivalent(take / "depth" / "cam0" / "000003.exr",
                             Chunk("1:6") / "depth" / "cam0" / "000003.exr"));
  const json run = ReadJson(take / "run.json");
  EXPECT_EQ(run["overlap_frames"], 2);
  EXPECT_EQ(run["frames"].size(), static_cast<size_t>(kFrames));
  EXPECT_TRUE(run["frames"]["2"]["track"]["key_frame_reason"] != "given template registered");
  // Scored over the blended frames only, no frame step lies outside the seam to compare it
  // with: the seam's line says so instead of printing "nan".
  const CommandResult e = RunCommand(Hair4d("eval --quiet --sequence-only --frames 0:4 --capture " +
                                            Capture().string() + " --out " + take.string()));
  ASSERT_EQ(e.exit_code, 0) << e.output;
  EXPECT_NE(e.output.find("chunk seam at frame 1 (3 frame steps)"), std::string::npos) << e.output;
  EXPECT_NE(e.output.find("no frame steps outside the seam"), std::string::npos) << e.output;
  EXPECT_EQ(e.output.find("nan"), std::string::npos) << e.output;
}

TEST_F(Chunks, MergeRefusesGapsOverlapsAndMissingFramesByName) {
  const fs::path take = local_.path() / "take";
  // A gap: frames 3:4 in no chunk.
  Check(RunChunk("4:6", Template()));
  CommandResult r = RunCommand(Merge(take, {Chunk("0:3"), Chunk("4:6")}));
  ExpectError(r, "frames 3:4 are in no chunk");
  ExpectError(r, Chunk("4:6").filename().string());
  // An overlap: both hold frame 4 and 5.
  r = RunCommand(Merge(take, {Chunk("0:3"), Chunk("3:6"), Chunk("4:6")}));
  ExpectError(r, "overlap");
  ExpectError(r, "4:6");
  // The capture's last frames in no chunk, unless asked for a part.
  r = RunCommand(Merge(take, {Chunk("0:3")}));
  ExpectError(r, "frames 0:3 of the capture's 0:6");
  EXPECT_FALSE(fs::exists(take / "run.json"));
  r = RunCommand(Merge(take, {Chunk("0:3")}, "--allow-partial"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  // A folder that is no chunk.
  ExpectError(RunCommand(Merge(local_.path() / "t2", {Chunk("0:3"), local_.path() / "none"})),
              "none: no such chunk folder");
}

TEST_F(Chunks, MergeRefusesChunksOfOtherTemplatesAndUnfinishedRuns) {
  const fs::path take = local_.path() / "take";
  // Without --template each chunk builds its own template.
  Check(RunChunk("3:6", "", "_own"));
  CommandResult r = RunCommand(Merge(take, {Chunk("0:3"), Chunk("3:6", "_own")}));
  ExpectError(r, "different options");
  // Another template file (built on frame 1).
  const fs::path other = local_.path() / "other.vtp";
  Check(Hair4d("template --quiet --frame 1 --capture " + Capture().string() + " --out " +
               other.string()));
  Check(RunChunk("3:6", other, "_other"));
  r = RunCommand(Merge(take, {Chunk("0:3"), Chunk("3:6", "_other")}));
  ExpectError(r, "first: 'template'");
  // A chunk whose run stopped before its sequence was written out.
  const fs::path stopped = local_.path() / "stopped";
  fs::copy(Chunk("3:6"), stopped, fs::copy_options::recursive);
  fs::remove(stopped / "sequence" / "hair.pvd");
  r = RunCommand(Merge(take, {Chunk("0:3"), stopped}));
  ExpectError(r, "rerun the same command");
  ExpectError(r, (stopped / "sequence" / "hair.pvd").string());
  EXPECT_FALSE(fs::exists(take / "run.json"));
  // One chunk, two merges: the first writes, a run into that folder is refused.
  Check(Merge(take, {Chunk("0:3")}, "--allow-partial"));
  ExpectError(
      RunCommand(Hair4d("run --quiet --capture " + Capture().string() + " --out " + take.string())),
      "belongs to another command");
}

// A take's head pass from the template (`hair4d head --capture --template`), then chunks with
// its poses (`run --head-poses`): each chunk starts from the head's motion since the template's
// frame, its head anchor comes from the template, and it runs no head stage of its own.
TEST_F(Chunks, ATakesHeadPassPlacesTheChunksOnOneHeadTrack) {
  const fs::path head = local_.path() / "head";
  Check(Hair4d("head --quiet --capture " + Capture().string() + " --template " +
               Template().string() + " --out " + head.string()));
  const fs::path poses = head / "head" / "head_pose.json";
  const json track = ReadJson(poses);
  ASSERT_EQ(track["frames"].size(), static_cast<size_t>(kFrames));
  for (const json& f : track["frames"]) EXPECT_TRUE(f.contains("pose")) << f.dump();
  const std::string with_poses =
      " --template " + Template().string() + " --head-poses " + poses.string();
  const fs::path mid = local_.path() / "mid", whole = local_.path() / "whole";
  Check(Hair4d("run --quiet --no-strands --capture " + Capture().string() + " --frames 3:6" +
               with_poses + " --out " + mid.string()));
  Check(Hair4d("run --quiet --no-strands --capture " + Capture().string() + with_poses + " --out " +
               whole.string()));
  const json run = ReadJson(mid / "run.json");
  EXPECT_EQ(run["options"]["head_poses"]["file"], fs::absolute(poses).string());
  const json& first = run["frames"]["3"]["track"];
  EXPECT_EQ(first["key_frame_reason"], "given template registered from the head pose");
  EXPECT_GT(first["head_anchors"].get<int>(), 0);
  EXPECT_FALSE(fs::exists(mid / "head")) << "the given poses replace the head stage";
  // The chunk lands where the whole run on the same head track has each vertex.
  const PolyData a = ReadPolyData(mid / "sequence" / "hair_000003.vtp");
  const PolyData b = ReadPolyData(whole / "sequence" / "hair_000003.vtp");
  ASSERT_EQ(a.points.size(), b.points.size());
  std::vector<double> apart;
  for (size_t v = 0; v < a.points.size(); ++v) apart.push_back((a.points[v] - b.points[v]).norm());
  std::nth_element(apart.begin(), apart.begin() + apart.size() / 2, apart.end());
  EXPECT_LT(apart[apart.size() / 2], 1e-3);

  // Bad input, each named.
  ExpectError(RunCommand(Hair4d("head --quiet --capture " + Capture().string() + " --template " +
                                Template().string() + " --frames 2:6 --out " +
                                (local_.path() / "h2").string())),
              "must start at the template's frame 0");
  ExpectError(RunCommand(Hair4d("head --quiet --template " + Template().string() + " --out " +
                                (local_.path() / "h3").string())),
              "--capture");
  const fs::path missing = local_.path() / "missing.json";
  ExpectError(RunCommand(Hair4d("run --quiet --no-strands --capture " + Capture().string() +
                                " --frames 0:1 --head-poses " + missing.string() + " --out " +
                                (local_.path() / "c1").string())),
              missing.string());
  const fs::path broken = local_.path() / "broken.json";
  WriteFileAtomically(broken, "{ not json");
  ExpectError(RunCommand(Hair4d("run --quiet --no-strands --capture " + Capture().string() +
                                " --frames 0:1 --head-poses " + broken.string() + " --out " +
                                (local_.path() / "c2").string())),
              broken.string());
}

TEST_F(Chunks, TemplateErrorsNameTheFile) {
  const fs::path out = local_.path() / "c";
  const fs::path missing = local_.path() / "missing.vtp";
  CommandResult r =
      RunCommand(Hair4d("run --quiet --capture " + Capture().string() +
                        " --frames 0:1 --template " + missing.string() + " --out " + out.string()));
  ExpectError(r, missing.string());
  ExpectError(r, "hair4d template");
  // A mesh that is not a template (no template_format field).
  const fs::path mesh = Chunk("0:3") / "meshes" / "000000.vtp";
  r = RunCommand(Hair4d("run --quiet --capture " + Capture().string() +
                        " --frames 0:1 --template " + mesh.string() + " --out " + out.string()));
  ExpectError(r, mesh.string());
  ExpectError(r, "not a hair4d template");
  EXPECT_FALSE(fs::exists(out / "depth"));
  // A frame outside the capture.
  ExpectError(RunCommand(Hair4d("template --quiet --frame 6 --capture " + Capture().string() +
                                " --out " + (local_.path() / "t.vtp").string())),
              "--frame");
  // Resuming a chunk with another template is refused: its frames would mix two templates.
  const fs::path other = local_.path() / "other.vtp";
  fs::copy_file(Template(), other);
  {
    PolyData t = ReadPolyData(other);
    t.points[0].x() += 1e-3;
    WritePolyData(other, t);
  }
  r = RunCommand(Hair4d("run --quiet --no-strands --capture " + Capture().string() +
                        " --frames 0:3 --template " + other.string() + " --out " +
                        Chunk("0:3").string()));
  ExpectError(r, "different options");
}

}  // namespace
}  // namespace hair4d
