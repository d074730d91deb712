// Fuzz target: the rig.json parser (core/io/rig_json). Any input either parses
// to a valid rig or throws FormatError; nothing else may escape (a crash, an
// nlohmann or std exception). A rig that parses must survive RigToJson and parse
// back to the same values.
#include <string>

#include "core/io/rig_json.h"
#include "core/util/error.h"
#include "fuzz/fuzz_support.h"

namespace {

bool SameCamera(const hair4d::Camera& a, const hair4d::Camera& b) {
  return a.name == b.name && a.width == b.width && a.height == b.height && a.fx == b.fx &&
         a.fy == b.fy && a.cx == b.cx && a.cy == b.cy && a.distortion == b.distortion &&
         a.R == b.R && a.t == b.t && a.time_offset_s == b.time_offset_s;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  hair4d::Rig rig;
  try {
    rig = hair4d::ParseRigJson(text, "rig.json");
  } catch (const hair4d::FormatError&) {
    return 0;
  }
  hair4d::Rig back;
  try {
    back = hair4d::ParseRigJson(hair4d::RigToJson(rig), "round trip");
  } catch (const hair4d::Error& e) {
    hair4d::fuzz::Fail(std::string("a parsed rig does not parse back: ") + e.what());
  }
  bool same = back.frame_rate_hz == rig.frame_rate_hz && back.cameras.size() == rig.cameras.size();
  for (size_t c = 0; same && c < rig.cameras.size(); ++c) {
    same = SameCamera(rig.cameras[c], back.cameras[c]);
  }
  if (!same) hair4d::fuzz::Fail("RigToJson does not round-trip a parsed rig");
  return 0;
}
