#include "core/io/rig_json.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <functional>
#include <nlohmann/json.hpp>

#include "core/util/error.h"
#include "core/util/file_util.h"
#include "tests/support/temp_dir.h"

namespace hair4d {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::TempDir;

constexpr const char* kSource = "capture/rig.json";

Rig SampleRig() {
  Rig rig;
  rig.frame_rate_hz = 100.0 / 3.0;
  for (int i = 0; i < 3; ++i) {
    Camera cam;
    cam.name = "cam" + std::to_string(i);
    cam.width = 640;
    cam.height = 480;
    cam.fx = 600.1 + i / 7.0;
    cam.fy = 600.3 + i / 9.0;
    cam.cx = 319.5 + 0.1;
    cam.cy = 239.5 - 1.0 / 3.0;
    cam.distortion = {-0.1 * i, 0.01, 1e-4, -2e-4, 0.001 / 3.0};
    cam.R =
        Eigen::AngleAxisd(0.3 + i, Eigen::Vector3d(0.2, 1.0, -0.1).normalized()).toRotationMatrix();
    cam.t = Eigen::Vector3d(0.1 * i, -0.05, 0.8 + 1.0 / 7.0);
    cam.time_offset_s = 1e-4 * i;
    rig.cameras.push_back(cam);
  }
  return rig;
}

// A valid rig as JSON, for tests that break one field at a time.
json SampleJson() { return json::parse(RigToJson(SampleRig())); }

// The message of the FormatError thrown when parsing `text`.
std::string ParseError(const std::string& text) {
  try {
    ParseRigJson(text, kSource);
  } catch (const FormatError& e) {
    return e.what();
  }
  return "(no FormatError)";
}
std::string ParseJsonError(const json& j) { return ParseError(j.dump()); }

std::string Cam0(const std::string& reason) {
  return std::string(kSource) + ": camera 'cam0': " + reason;
}
std::string Top(const std::string& reason) { return std::string(kSource) + ": " + reason; }

void ExpectSameRig(const Rig& a, const Rig& b) {
  EXPECT_EQ(a.frame_rate_hz, b.frame_rate_hz);
  ASSERT_EQ(a.cameras.size(), b.cameras.size());
  for (size_t i = 0; i < a.cameras.size(); ++i) {
    const Camera& x = a.cameras[i];
    const Camera& y = b.cameras[i];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.width, y.width);
    EXPECT_EQ(x.height, y.height);
    EXPECT_EQ(x.fx, y.fx);
    EXPECT_EQ(x.fy, y.fy);
    EXPECT_EQ(x.cx, y.cx);
    EXPECT_EQ(x.cy, y.cy);
    EXPECT_EQ(x.distortion, y.distortion);
    EXPECT_EQ(x.R, y.R);  // bit-exact
    EXPECT_EQ(x.t, y.t);
    EXPECT_EQ(x.time_offset_s, y.time_offset_s);
  }
}

TEST(RigJson, WriteReadRoundTripIsBitExact) {
  TempDir dir;
  const Rig rig = SampleRig();
  WriteRigJson(rig, dir / "rig.json");
  ExpectSameRig(rig, ReadRigJson(dir / "rig.json"));
  EXPECT_EQ(RemoveTemporaryLeftovers(dir.path()), 0);
}

TEST(RigJson, OptionalFieldsDefaultToZero) {
  json j = SampleJson();
  j["cameras"][0].erase("distortion");
  j["cameras"][0].erase("time_offset_s");
  const Rig rig = ParseRigJson(j.dump(), kSource);
  EXPECT_FALSE(rig.cameras[0].HasDistortion());
  EXPECT_EQ(rig.cameras[0].time_offset_s, 0.0);
}

TEST(RigJson, MissingFileIsIoErrorNamingIt) {
  TempDir dir;
  try {
    ReadRigJson(dir / "rig.json");
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()), (dir / "rig.json").string() + ": file does not exist");
  }
}

TEST(RigJson, MessagesNameTheFileWhenReadFromDisk) {
  TempDir dir;
  json j = SampleJson();
  j["cameras"][1]["K"][1] = -3;
  WriteFileAtomically(dir / "rig.json", j.dump());
  try {
    ReadRigJson(dir / "rig.json");
    FAIL() << "expected FormatError";
  } catch (const FormatError& e) {
    EXPECT_EQ(std::string(e.what()), (dir / "rig.json").string() +
                                         ": camera 'cam1': field 'K': focal lengths must be "
                                         "positive (got fx=600.243, fy=-3)");
  }
}

TEST(RigJson, MalformedJsonIncludingBareNaN) {
  std::string text = SampleJson().dump();
  const size_t at = text.find("\"frame_rate_hz\":") + std::string("\"frame_rate_hz\":").size();
  const size_t end = text.find_first_of(",}", at);
  text.replace(at, end - at, "NaN");
  EXPECT_EQ(ParseError(text).rfind(Top("malformed JSON at byte "), 0), 0u) << ParseError(text);
  EXPECT_EQ(ParseError("{\"frame_rate_hz\": 100,").rfind(Top("malformed JSON at byte "), 0), 0u);
  EXPECT_EQ(ParseError(""), Top("malformed JSON at byte 1"));
}

TEST(RigJson, TopLevelMustBeObject) {
  EXPECT_EQ(ParseError("[1, 2]"), Top("top level must be a JSON object"));
}

TEST(RigJson, NullValueIsNotAFiniteNumber) {
  json j = SampleJson();
  j["cameras"][0]["K"][2] = nullptr;
  EXPECT_EQ(ParseJsonError(j), Cam0("field 'K[2]' must be a finite number (got null)"));
  j = SampleJson();
  j["cameras"][0]["time_offset_s"] = nullptr;
  EXPECT_EQ(ParseJsonError(j), Cam0("field 'time_offset_s' must be a finite number (got null)"));
  j = SampleJson();
  j["frame_rate_hz"] = nullptr;
  EXPECT_EQ(ParseJsonError(j), Top("field 'frame_rate_hz' must be a finite number (got null)"));
}

TEST(RigJson, StringWhereNumberExpected) {
  json j = SampleJson();
  j["cameras"][0]["t"][1] = "0.5";
  EXPECT_EQ(ParseJsonError(j), Cam0("field 't[1]' must be a finite number (got \"0.5\")"));
}

TEST(RigJson, OverflowingNumberIsRejected) {
  std::string text = SampleJson().dump();
  const std::string key = "\"time_offset_s\":";
  const size_t at = text.find(key) + key.size();
  text.replace(at, text.find_first_of(",}", at) - at, "1e999");
  EXPECT_EQ(ParseError(text), Top("malformed JSON: number overflow parsing '1e999'"));
}

TEST(RigJson, RotationNotOrthonormal) {
  json j = SampleJson();
  j["cameras"][0]["R"] = {1, 0, 0, 0, 1, 0, 0, 0, 1.001};
  EXPECT_EQ(ParseJsonError(j),
            Cam0("field 'R' is not orthonormal (max |R R^T - I| = 0.002001, tolerance 1e-6)"));
}

TEST(RigJson, RotationWithDeterminantMinusOne) {
  json j = SampleJson();
  j["cameras"][0]["R"] = {1, 0, 0, 0, 1, 0, 0, 0, -1};
  EXPECT_EQ(ParseJsonError(j), Cam0("field 'R' is a reflection (det = -1), not a rotation"));
}

TEST(RigJson, NegativeOrZeroFocalLength) {
  json j = SampleJson();
  j["cameras"][0]["K"][0] = -500.0;
  EXPECT_EQ(ParseJsonError(j),
            Cam0("field 'K': focal lengths must be positive (got fx=-500, fy=600.3)"));
  j["cameras"][0]["K"][0] = 0;
  EXPECT_EQ(ParseJsonError(j),
            Cam0("field 'K': focal lengths must be positive (got fx=0, fy=600.3)"));
}

TEST(RigJson, ZeroOrNegativeOrFractionalImageSize) {
  json j = SampleJson();
  j["cameras"][0]["width"] = 0;
  EXPECT_EQ(ParseJsonError(j), Cam0("field 'width' must be a positive image size (got 0)"));
  j = SampleJson();
  j["cameras"][0]["height"] = -480;
  EXPECT_EQ(ParseJsonError(j), Cam0("field 'height' must be a positive image size (got -480)"));
  j = SampleJson();
  j["cameras"][0]["width"] = 640.5;
  EXPECT_EQ(ParseJsonError(j), Cam0("field 'width' must be an integer (got 640.5)"));
}

TEST(RigJson, DuplicateCameraName) {
  json j = SampleJson();
  j["cameras"][2]["name"] = "cam1";
  EXPECT_EQ(ParseJsonError(j), std::string(kSource) + ": camera 'cam1': duplicate camera name");
}

TEST(RigJson, EmptyOrMissingCameraName) {
  json j = SampleJson();
  j["cameras"][1]["name"] = "";
  EXPECT_EQ(ParseJsonError(j), std::string(kSource) + ": camera #1: field 'name' is empty");
  j = SampleJson();
  j["cameras"][1].erase("name");
  EXPECT_EQ(ParseJsonError(j), std::string(kSource) + ": camera #1: field 'name' is missing");
  j = SampleJson();
  j["cameras"][1]["name"] = 7;
  EXPECT_EQ(ParseJsonError(j), std::string(kSource) + ": camera #1: field 'name' must be a string");
}

TEST(RigJson, UnknownKeyAtTopLevelAndInCamera) {
  json j = SampleJson();
  j["fps"] = 100;
  EXPECT_EQ(ParseJsonError(j), Top("unknown key 'fps'"));
  j = SampleJson();
  j["cameras"][0]["focal"] = 600;
  EXPECT_EQ(ParseJsonError(j), Cam0("unknown key 'focal'"));
}

TEST(RigJson, MissingRequiredFields) {
  for (const char* field : {"width", "height", "K", "R", "t"}) {
    json j = SampleJson();
    j["cameras"][0].erase(field);
    EXPECT_EQ(ParseJsonError(j), Cam0(std::string("field '") + field + "' is missing"));
  }
  for (const char* field : {"frame_rate_hz", "cameras"}) {
    json j = SampleJson();
    j.erase(field);
    EXPECT_EQ(ParseJsonError(j), Top(std::string("field '") + field + "' is missing"));
  }
}

TEST(RigJson, CamerasEmptyOrNotAnArrayOrNotObjects) {
  json j = SampleJson();
  j["cameras"] = json::array();
  EXPECT_EQ(ParseJsonError(j), Top("field 'cameras' is empty"));
  j["cameras"] = json::object();
  EXPECT_EQ(ParseJsonError(j), Top("field 'cameras' must be an array"));
  j["cameras"] = {1};
  EXPECT_EQ(ParseJsonError(j), Top("camera #0: must be a JSON object"));
}

TEST(RigJson, FrameRateMustBePositive) {
  json j = SampleJson();
  j["frame_rate_hz"] = 0;
  EXPECT_EQ(ParseJsonError(j), Top("field 'frame_rate_hz' must be > 0 (got 0)"));
  j["frame_rate_hz"] = -25;
  EXPECT_EQ(ParseJsonError(j), Top("field 'frame_rate_hz' must be > 0 (got -25)"));
}

TEST(RigJson, WrongArrayLengths) {
  json j = SampleJson();
  j["cameras"][0]["K"] = {600, 600, 320};
  EXPECT_EQ(ParseJsonError(j), Cam0("field 'K' must be an array of 4 numbers (got [600,600,320])"));
  j = SampleJson();
  j["cameras"][0]["distortion"] = {0, 0, 0, 0};
  EXPECT_EQ(ParseJsonError(j),
            Cam0("field 'distortion' must be an array of 5 numbers (got [0,0,0,0])"));
  j = SampleJson();
  j["cameras"][0]["R"] = {1, 0, 0, 0, 1, 0, 0, 0};
  EXPECT_EQ(ParseJsonError(j),
            Cam0("field 'R' must be an array of 9 numbers (got [1,0,0,0,1,0,0,0])"));
  j = SampleJson();
  j["cameras"][0]["t"] = 0.5;
  EXPECT_EQ(ParseJsonError(j), Cam0("field 't' must be an array of 3 numbers (got 0.5)"));
}

// Found with the rig.json fuzz target (docs/FUZZING.md): the message excerpt
// used to dump() the value, recursing once per level until the stack overflowed.
TEST(RigJson, DeeplyNestedFieldIsAnErrorNotAStackOverflow) {
  constexpr int kDepth = 200000;
  std::string text = SampleJson().dump();
  const std::string k = "\"K\":";
  const size_t at = text.find(k);
  ASSERT_NE(at, std::string::npos);
  const size_t end = text.find(']', at);
  text.replace(at + k.size(), end + 1 - (at + k.size()),
               std::string(kDepth, '[') + std::string(kDepth, ']'));
  EXPECT_EQ(ParseError(text), Cam0("field 'K' must be an array of 4 numbers (got [...])"));
  EXPECT_EQ(ParseError(text.replace(at + k.size(), 2 * kDepth, "[[[1]]]")),
            Cam0("field 'K' must be an array of 4 numbers (got [[[1]]])"));
}

TEST(RigJson, ValidateRigInMemoryUsesSameRules) {
  Rig rig = SampleRig();
  rig.cameras[2].t.x() = std::numeric_limits<double>::infinity();
  try {
    ValidateRig(rig, "preset");
    FAIL() << "expected FormatError";
  } catch (const FormatError& e) {
    EXPECT_EQ(std::string(e.what()), "preset: camera 'cam2': field 't[0]' must be finite");
  }
}

TEST(RigJson, WriteRejectsInvalidRigAndWritesNothing) {
  TempDir dir;
  Rig rig = SampleRig();
  rig.cameras[0].fy = -1;
  const fs::path path = dir / "rig.json";
  EXPECT_THROW(WriteRigJson(rig, path), FormatError);
  EXPECT_FALSE(fs::exists(path));
}

}  // namespace
}  // namespace hair4d
