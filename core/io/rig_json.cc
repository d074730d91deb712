#include "core/io/rig_json.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "core/util/error.h"
#include "core/util/file_util.h"

namespace hair4d {
namespace {

using nlohmann::json;

constexpr double kMaxOrthonormalityError = 1e-6;

std::string CameraSubject(const std::string& source, const std::string& camera) {
  return source + ": camera '" + camera + "'";
}

// Nesting depth of arrays and objects, counting at most `limit` levels (so the
// recursion stays shallow whatever the input).
int NestingDepth(const json& value, int limit) {
  if (limit == 0 || !value.is_structured()) return 0;
  int deepest = 0;
  for (const json& child : value) deepest = std::max(deepest, NestingDepth(child, limit - 1));
  return deepest + 1;
}

// A short excerpt of `value` for messages. dump() recurses once per nesting
// level, so a deeply nested value (100,000 nested arrays overflowed the stack;
// found with the rig.json fuzz target, docs/FUZZING.md) is shown as "[...]" or "{...}".
std::string Describe(const json& value) {
  constexpr int kMaxDumpedDepth = 8;
  if (NestingDepth(value, kMaxDumpedDepth + 1) > kMaxDumpedDepth) {
    return value.is_array() ? "[...]" : "{...}";
  }
  std::string s = value.dump();
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}

void CheckKeys(const json& object, const std::set<std::string>& allowed,
               const std::string& subject) {
  for (auto it = object.begin(); it != object.end(); ++it) {
    if (allowed.count(it.key()) == 0) {
      throw FormatError(subject, "unknown key '" + it.key() + "'");
    }
  }
}

const json& Require(const json& object, const std::string& key, const std::string& subject) {
  auto it = object.find(key);
  if (it == object.end()) throw FormatError(subject, "field '" + key + "' is missing");
  return *it;
}

// JSON has no NaN or infinity; nlohmann turns them into null, and some writers
// emit the bare words. Both are reported as "not a finite number".
double ReadNumber(const json& value, const std::string& field, const std::string& subject) {
  if (!value.is_number()) {
    throw FormatError(
        subject, "field '" + field + "' must be a finite number (got " + Describe(value) + ")");
  }
  const double x = value.get<double>();
  if (!std::isfinite(x)) {
    throw FormatError(subject, "field '" + field + "' must be a finite number");
  }
  return x;
}

int ReadPositiveInt(const json& value, const std::string& field, const std::string& subject) {
  if (!value.is_number_integer()) {
    throw FormatError(subject,
                      "field '" + field + "' must be an integer (got " + Describe(value) + ")");
  }
  const long long v = value.get<long long>();
  if (v <= 0 || v > 1 << 20) {
    throw FormatError(subject, "field '" + field + "' must be a positive image size (got " +
                                   std::to_string(v) + ")");
  }
  return static_cast<int>(v);
}

std::vector<double> ReadArray(const json& value, size_t size, const std::string& field,
                              const std::string& subject) {
  if (!value.is_array() || value.size() != size) {
    throw FormatError(subject, "field '" + field + "' must be an array of " + std::to_string(size) +
                                   " numbers (got " + Describe(value) + ")");
  }
  std::vector<double> out;
  for (size_t i = 0; i < size; ++i) {
    out.push_back(ReadNumber(value[i], field + "[" + std::to_string(i) + "]", subject));
  }
  return out;
}

std::string Fmt(double x) {
  std::ostringstream s;
  s.precision(6);
  s << x;
  return s.str();
}

void ValidateCamera(const Camera& cam, const std::string& subject) {
  auto finite = [&](double x, const std::string& field) {
    if (!std::isfinite(x)) throw FormatError(subject, "field '" + field + "' must be finite");
  };
  if (cam.width <= 0 || cam.height <= 0) {
    throw FormatError(subject, "fields 'width'/'height' must be positive (got " +
                                   std::to_string(cam.width) + "x" + std::to_string(cam.height) +
                                   ")");
  }
  finite(cam.fx, "K[0]");
  finite(cam.fy, "K[1]");
  finite(cam.cx, "K[2]");
  finite(cam.cy, "K[3]");
  if (cam.fx <= 0 || cam.fy <= 0) {
    throw FormatError(subject, "field 'K': focal lengths must be positive (got fx=" + Fmt(cam.fx) +
                                   ", fy=" + Fmt(cam.fy) + ")");
  }
  for (int i = 0; i < 5; ++i) finite(cam.distortion[i], "distortion[" + std::to_string(i) + "]");
  for (int i = 0; i < 9; ++i) finite(cam.R(i / 3, i % 3), "R[" + std::to_string(i) + "]");
  for (int i = 0; i < 3; ++i) finite(cam.t(i), "t[" + std::to_string(i) + "]");
  finite(cam.time_offset_s, "time_offset_s");
  const double orth_error =
      (cam.R * cam.R.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (orth_error > kMaxOrthonormalityError) {
    throw FormatError(subject, "field 'R' is not orthonormal (max |R R^T - I| = " +
                                   Fmt(orth_error) + ", tolerance 1e-6)");
  }
  if (cam.R.determinant() < 0) {
    throw FormatError(subject, "field 'R' is a reflection (det = -1), not a rotation");
  }
}

}  // namespace

void ValidateRig(const Rig& rig, const std::string& source) {
  if (!std::isfinite(rig.frame_rate_hz) || rig.frame_rate_hz <= 0) {
    throw FormatError(source,
                      "field 'frame_rate_hz' must be > 0 (got " + Fmt(rig.frame_rate_hz) + ")");
  }
  if (rig.cameras.empty()) throw FormatError(source, "field 'cameras' is empty");
  std::set<std::string> names;
  for (size_t i = 0; i < rig.cameras.size(); ++i) {
    const Camera& cam = rig.cameras[i];
    if (cam.name.empty()) {
      throw FormatError(source + ": camera #" + std::to_string(i), "field 'name' is empty");
    }
    if (!names.insert(cam.name).second) {
      throw FormatError(CameraSubject(source, cam.name), "duplicate camera name");
    }
    ValidateCamera(cam, CameraSubject(source, cam.name));
  }
}

Rig ParseRigJson(const std::string& text, const std::string& source) {
  json root;
  try {
    root = json::parse(text);
  } catch (const json::parse_error& e) {
    // e.byte is the position of the error.
    throw FormatError(source, "malformed JSON at byte " + std::to_string(e.byte));
  } catch (const json::exception& e) {
    // Numbers such as 1e999 overflow a double (out_of_range.406).
    std::string what = e.what();
    const size_t bracket = what.find("] ");
    if (bracket != std::string::npos) what = what.substr(bracket + 2);
    throw FormatError(source, "malformed JSON: " + what);
  }
  if (!root.is_object()) throw FormatError(source, "top level must be a JSON object");
  CheckKeys(root, {"frame_rate_hz", "cameras"}, source);

  Rig rig;
  rig.frame_rate_hz = ReadNumber(Require(root, "frame_rate_hz", source), "frame_rate_hz", source);
  const json& cameras = Require(root, "cameras", source);
  if (!cameras.is_array()) throw FormatError(source, "field 'cameras' must be an array");

  for (size_t i = 0; i < cameras.size(); ++i) {
    const json& c = cameras[i];
    std::string subject = source + ": camera #" + std::to_string(i);
    if (!c.is_object()) throw FormatError(subject, "must be a JSON object");
    const json& name = Require(c, "name", subject);
    if (!name.is_string()) throw FormatError(subject, "field 'name' must be a string");
    Camera cam;
    cam.name = name.get<std::string>();
    if (!cam.name.empty()) subject = CameraSubject(source, cam.name);
    CheckKeys(c, {"name", "width", "height", "K", "distortion", "R", "t", "time_offset_s"},
              subject);
    cam.width = ReadPositiveInt(Require(c, "width", subject), "width", subject);
    cam.height = ReadPositiveInt(Require(c, "height", subject), "height", subject);
    const auto k = ReadArray(Require(c, "K", subject), 4, "K", subject);
    cam.fx = k[0];
    cam.fy = k[1];
    cam.cx = k[2];
    cam.cy = k[3];
    if (c.contains("distortion")) {
      const auto d = ReadArray(c["distortion"], 5, "distortion", subject);
      for (int j = 0; j < 5; ++j) cam.distortion[j] = d[j];
    }
    const auto r = ReadArray(Require(c, "R", subject), 9, "R", subject);
    for (int j = 0; j < 9; ++j) cam.R(j / 3, j % 3) = r[j];
    const auto t = ReadArray(Require(c, "t", subject), 3, "t", subject);
    cam.t = Eigen::Vector3d(t[0], t[1], t[2]);
    if (c.contains("time_offset_s")) {
      cam.time_offset_s = ReadNumber(c["time_offset_s"], "time_offset_s", subject);
    }
    rig.cameras.push_back(cam);
  }
  ValidateRig(rig, source);
  return rig;
}

Rig ReadRigJson(const std::filesystem::path& path) {
  return ParseRigJson(ReadFile(path), path.string());
}

std::string RigToJson(const Rig& rig) {
  json root;
  root["frame_rate_hz"] = rig.frame_rate_hz;
  root["cameras"] = json::array();
  for (const Camera& cam : rig.cameras) {
    json c;
    c["name"] = cam.name;
    c["width"] = cam.width;
    c["height"] = cam.height;
    c["K"] = {cam.fx, cam.fy, cam.cx, cam.cy};
    c["distortion"] = std::vector<double>(cam.distortion.begin(), cam.distortion.end());
    std::vector<double> r;
    for (int j = 0; j < 9; ++j) r.push_back(cam.R(j / 3, j % 3));
    c["R"] = r;
    c["t"] = {cam.t.x(), cam.t.y(), cam.t.z()};
    c["time_offset_s"] = cam.time_offset_s;
    root["cameras"].push_back(c);
  }
  return root.dump(2) + "\n";
}

void WriteRigJson(const Rig& rig, const std::filesystem::path& path) {
  ValidateRig(rig, path.string());
  WriteFileAtomically(path, RigToJson(rig));
}

}  // namespace hair4d
