// `hair4d export-usd OUT` end to end: the command line, its output and its errors. What the
// stage holds is checked in tests/pipeline/strands_usd_test.cc.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "core/util/subprocess.h"
#include "pipeline/output_folder.h"
#include "pipeline/python_env.h"
#include "tests/support/temp_dir.h"

namespace hair4d {
namespace {

namespace fs = std::filesystem;
using testing::CommandResult;
using testing::RunCommand;

using testing::Hair4d;

// Two frames of two strands (3 and 4 points) sliding 1 mm per frame along x.
void WriteTwoFrames(const fs::path& out) {
  Rig rig;
  rig.frame_rate_hz = 100;
  const OutputFolder folder(out, rig);
  for (int f = 0; f < 2; ++f) {
    StrandSet set;
    set.frame = f;
    set.time_s = f / 100.0;
    set.next_id = 2;
    for (int id = 0; id < 2; ++id) {
      Strand strand;
      strand.id = id;
      for (int k = 0; k < 3 + id; ++k) {
        strand.points.emplace_back(0.001f * f + 0.01f * id, -0.01f * k, 0.05f);
      }
      strand.directions = PolylineTangents(strand.points);
      strand.confidence.assign(strand.points.size(), 1.0f);
      strand.velocity.assign(strand.points.size(), Eigen::Vector3f(0.1f, 0, 0));
      set.strands.push_back(strand);
    }
    folder.WriteStrands(set);
  }
}

TEST(ExportUsdCommand, AnswersHelpWithItsOptions) {
  const CommandResult r = RunCommand(Hair4d("export-usd --help"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  for (const char* option : {"OUT", "--python", "--frame-rate-hz", "--width-m", "--world-up"}) {
    EXPECT_NE(r.output.find(option), std::string::npos) << option << "\n" << r.output;
  }
  EXPECT_NE(RunCommand(Hair4d("--help")).output.find("export-usd"), std::string::npos);
}

TEST(ExportUsdCommand, WritesStrandsUsdAndSaysWhere) {
  ASSERT_TRUE(PythonHasModule(FindPython(""), "pxr.UsdGeom"))
      << FindPython("") << " cannot import pxr; scripts/setup.sh makes the environment";
  testing::TempDir dir;
  WriteTwoFrames(dir.path());
  const CommandResult r =
      RunCommand(Hair4d("export-usd " + dir.path().string() + " --frame-rate-hz 100 --quiet"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const fs::path usd = dir / "strands" / "strands.usd";
  EXPECT_NE(r.output.find("export-usd: wrote " + usd.string() + ": 2 strands, 2 frames at 100 fps"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("Blender: File > Import > Universal Scene Description"),
            std::string::npos);
  ASSERT_TRUE(fs::exists(usd));
  const ProcessResult stage = RunProcess(
      {FindPython(""), "-c",
       "import sys; from pxr import Usd, UsdGeom; s = Usd.Stage.Open(sys.argv[1]); "
       "c = UsdGeom.BasisCurves(s.GetPrimAtPath('/Hair/Strands')); "
       "print(list(c.GetCurveVertexCountsAttr().Get()), c.GetPointsAttr().GetNumTimeSamples())",
       usd.string()});
  EXPECT_EQ(stage.output, "[3, 4] 2\n");
}

// "-y" looks like a flag; the command line must take it as --world-up's value.
TEST(ExportUsdCommand, WorldUpMinusYTurnsTheRoot) {
  ASSERT_TRUE(PythonHasModule(FindPython(""), "pxr.UsdGeom"))
      << FindPython("") << " cannot import pxr; scripts/setup.sh makes the environment";
  testing::TempDir dir;
  WriteTwoFrames(dir.path());
  const CommandResult r = RunCommand(
      Hair4d("export-usd " + dir.path().string() + " --frame-rate-hz 100 --world-up -y --quiet"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const ProcessResult stage =
      RunProcess({FindPython(""), "-c",
                  "import sys; from pxr import Usd; s = Usd.Stage.Open(sys.argv[1]); "
                  "print(s.GetPrimAtPath('/Hair').GetAttribute('xformOp:rotateX').Get())",
                  (dir / "strands" / "strands.usd").string()});
  EXPECT_EQ(stage.output, "180.0\n");
}

TEST(ExportUsdCommand, FolderWithoutStrandsIsAClearError) {
  testing::TempDir dir;
  const CommandResult r = RunCommand(Hair4d("export-usd " + dir.path().string()));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.output, "error: " + (dir / "strands").string() +
                          ": missing: there are no strands to export (strands_NNNNNN.vtp files)\n");
}

TEST(ExportUsdCommand, PythonThatDoesNotRunIsAClearError) {
  testing::TempDir dir;
  WriteTwoFrames(dir.path());
  const CommandResult r = RunCommand(Hair4d("export-usd " + dir.path().string() +
                                            " --frame-rate-hz 100 --python /nonexistent/python3"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.output, "error: /nonexistent/python3: cannot run: No such file or directory\n");
}

TEST(ExportUsdCommand, BadWorldUpIsRefusedByTheCommandLine) {
  const CommandResult r = RunCommand(Hair4d("export-usd /tmp --world-up z"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--world-up"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace hair4d
