// `hair4d synth --head-motion`: the preset's motion goes into scene.json, explicit
// --yaw-deg etc. override it, and out-of-range values are refused by flag.
#include <gtest/gtest.h>

#include <cmath>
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

const char* const kTiny = " --frames 1 --strands 100 --width 32 --height 24 --quiet";
constexpr double kDeg = M_PI / 180.0;

json HeadMotion(const fs::path& capture) {
  return json::parse(ReadFile(capture / "groundtruth" / "scene.json"))["head_motion"];
}

TEST(SynthHeadMotion, FastPresetAndOverridesGoIntoTheScene) {
  testing::TempDir dir;
  CommandResult r =
      RunCommand(Hair4d("synth --out " + (dir / "fast").string() + " --head-motion fast" + kTiny));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  json m = HeadMotion(dir / "fast");
  EXPECT_NEAR(m["yaw_amplitude_rad"].get<double>(), 45 * kDeg, 1e-12);
  EXPECT_EQ(m["yaw_frequency_hz"], 1.0);
  EXPECT_NEAR(m["nod_amplitude_rad"].get<double>(), 15 * kDeg, 1e-12);
  EXPECT_EQ(m["nod_frequency_hz"], 1.3);
  EXPECT_TRUE(fs::exists(dir / "fast" / "groundtruth" / "head" / "000000.json"));

  r = RunCommand(Hair4d("synth --out " + (dir / "custom").string() +
                        " --head-motion fast --yaw-deg 30 --nod-hz 2" + kTiny));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  m = HeadMotion(dir / "custom");
  EXPECT_NEAR(m["yaw_amplitude_rad"].get<double>(), 30 * kDeg, 1e-12);
  EXPECT_EQ(m["yaw_frequency_hz"], 1.0);
  EXPECT_EQ(m["nod_frequency_hz"], 2.0);

  // The slow preset is the default: the same scene, byte for byte.
  r = RunCommand(Hair4d("synth --out " + (dir / "default").string() + kTiny));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = RunCommand(Hair4d("synth --out " + (dir / "slow").string() + " --head-motion slow" + kTiny));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(ReadFile(dir / "default" / "groundtruth" / "scene.json"),
            ReadFile(dir / "slow" / "groundtruth" / "scene.json"));
  EXPECT_EQ(ReadFile(dir / "default" / "cam0" / "000000.png"),
            ReadFile(dir / "slow" / "cam0" / "000000.png"));
}

TEST(SynthHeadMotion, OutOfRangeValuesAreRefusedByFlag) {
  testing::TempDir dir;
  const std::string out = " --out " + (dir / "c").string();
  testing::ExpectError(RunCommand(Hair4d("synth" + out + " --yaw-deg 70" + kTiny)),
                       "--yaw-deg: 70 is outside [0, 60] deg");
  testing::ExpectError(RunCommand(Hair4d("synth" + out + " --nod-deg -1" + kTiny)),
                       "--nod-deg: -1 is outside [0, 30] deg");
  testing::ExpectError(RunCommand(Hair4d("synth" + out + " --yaw-hz 6" + kTiny)),
                       "--yaw-hz: 6 is outside [0, 5] Hz");
  EXPECT_FALSE(fs::exists(dir / "c"));
}

}  // namespace
}  // namespace hair4d
