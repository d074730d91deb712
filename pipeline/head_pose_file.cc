#include "pipeline/head_pose_file.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/util/error.h"
#include "core/util/file_util.h"

namespace hair4d {
namespace {

using json = nlohmann::json;

constexpr double kMaxRotationDefect = 1e-4;  // max |R R^T - I| of a pose's rotation

json Rows(const Eigen::Matrix3d& m) {
  json rows = json::array();
  for (int r = 0; r < 3; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2)});
  return rows;
}

json Vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

Eigen::Matrix3d MatrixOf(const json& rows, const std::string& path, const std::string& what) {
  if (!rows.is_array() || rows.size() != 3) throw FormatError(path, what + " is not 3 rows");
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r) {
    if (!rows[r].is_array() || rows[r].size() != 3)
      throw FormatError(path, what + " row " + std::to_string(r) + " is not 3 numbers");
    for (int c = 0; c < 3; ++c) {
      if (!rows[r][c].is_number())
        throw FormatError(path, what + " has a value that is not a number");
      m(r, c) = rows[r][c].get<double>();
    }
  }
  return m;
}

Eigen::Vector3d VectorOf(const json& v, const std::string& path, const std::string& what) {
  if (!v.is_array() || v.size() != 3) throw FormatError(path, what + " is not 3 numbers");
  Eigen::Vector3d out;
  for (int k = 0; k < 3; ++k) {
    if (!v[k].is_number()) throw FormatError(path, what + " has a value that is not a number");
    out[k] = v[k].get<double>();
  }
  return out;
}

}  // namespace

const HeadPoseRecord* HeadPoseFile::Find(int frame) const {
  const auto it = std::lower_bound(frames.begin(), frames.end(), frame,
                                   [](const HeadPoseRecord& r, int f) { return r.frame < f; });
  return it != frames.end() && it->frame == frame ? &*it : nullptr;
}

void HeadPoseFile::Put(const HeadPoseRecord& record) {
  const auto it = std::lower_bound(frames.begin(), frames.end(), record.frame,
                                   [](const HeadPoseRecord& r, int f) { return r.frame < f; });
  if (it != frames.end() && it->frame == record.frame) {
    *it = record;
  } else {
    frames.insert(it, record);
  }
}

HeadPoseRecord RecordOfStep(const HeadStep& step, double frame_rate_hz) {
  HeadPoseRecord r;
  r.frame = step.frame;
  r.time_s = step.frame / frame_rate_hz;
  r.pose = step.pose;
  r.ess_share = step.ess_share;
  r.confidence = step.confidence;
  r.views_used = step.views_used;
  r.views_empty = step.views_empty;
  r.anchored = step.anchored;
  r.resampled = step.resampled;
  return r;
}

void WriteHeadPoseFile(const std::filesystem::path& path, const HeadPoseFile& file) {
  json frames = json::array();
  for (const HeadPoseRecord& r : file.frames) {
    json pose = nullptr;
    if (r.pose) pose = {{"R", Rows(r.pose->linear())}, {"t_m", Vec(r.pose->translation())}};
    frames.push_back({{"frame", r.frame},
                      {"time_s", r.time_s},
                      {"pose", pose},
                      {"ess", r.ess_share},
                      {"confidence", r.confidence},
                      {"views_used", r.views_used},
                      {"views_empty", r.views_empty},
                      {"anchored", r.anchored},
                      {"resampled", r.resampled}});
  }
  const json doc = {{"format", "hair4d_head_pose"},
                    {"version", 1},
                    {"frame_rate_hz", file.frame_rate_hz},
                    {"proxy",
                     {{"centre_m", Vec(file.proxy.centre_m)},
                      {"axes", Rows(file.proxy.axes)},
                      {"semi_axes_m", Vec(file.proxy.semi_axes_m)}}},
                    {"frames", frames}};
  WriteFileAtomically(path, doc.dump(1) + "\n");
}

HeadPoseFile ReadHeadPoseFile(const std::filesystem::path& path) {
  const std::string source = path.string();
  if (!std::filesystem::exists(path)) throw IoError(source, "is missing");
  json root;
  try {
    root = json::parse(ReadFile(path));
  } catch (const json::exception& e) {
    throw FormatError(source, std::string("not valid JSON: ") + e.what());
  }
  if (!root.is_object()) throw FormatError(source, "not a JSON object");
  if (root.value("format", json()) != "hair4d_head_pose")
    throw FormatError(source, "\"format\" is not \"hair4d_head_pose\" (not a head pose file)");
  if (root.value("version", json()) != 1)
    throw FormatError(source,
                      "\"version\" is not 1 (got " + root.value("version", json()).dump() + ")");
  if (!root.contains("frames") || !root["frames"].is_array())
    throw FormatError(source, "\"frames\" must be an array");
  const auto finite_array = [&](const json& a, size_t n, const std::string& where) {
    if (!a.is_array() || a.size() != n)
      throw FormatError(source, where + " must be an array of " + std::to_string(n) + " numbers");
    for (const json& v : a)
      if (!v.is_number() || !std::isfinite(v.get<double>()))
        throw FormatError(source, where + " must hold finite numbers (got " + a.dump() + ")");
  };
  const auto number = [](const json& entry, const char* key, double fallback) {
    return entry.contains(key) && entry[key].is_number() ? entry[key].get<double>() : fallback;
  };
  HeadPoseFile file;
  file.frame_rate_hz = number(root, "frame_rate_hz", 0.0);
  if (root.contains("proxy") && root["proxy"].is_object()) {
    const json& proxy = root["proxy"];
    // The proxy is for display; the fields that are there are read.
    if (proxy.contains("centre_m"))
      file.proxy.centre_m = VectorOf(proxy["centre_m"], source, "proxy.centre_m");
    if (proxy.contains("axes")) file.proxy.axes = MatrixOf(proxy["axes"], source, "proxy.axes");
    if (proxy.contains("semi_axes_m"))
      file.proxy.semi_axes_m = VectorOf(proxy["semi_axes_m"], source, "proxy.semi_axes_m");
  }
  for (size_t i = 0; i < root["frames"].size(); ++i) {
    const json& entry = root["frames"][i];
    const std::string where = "frames[" + std::to_string(i) + "]";
    if (!entry.is_object() || !entry.contains("frame") || !entry["frame"].is_number_integer() ||
        entry["frame"].get<int64_t>() < 0 || entry["frame"].get<int64_t>() > 100000000)
      throw FormatError(source, where + " must be an object with a non-negative integer \"frame\"");
    HeadPoseRecord r;
    r.frame = entry["frame"].get<int>();
    const std::string at = where + " (frame " + std::to_string(r.frame) + ")";
    if (file.Find(r.frame) != nullptr) throw FormatError(source, at + " repeats an earlier frame");
    if (!file.frames.empty() && r.frame < file.frames.back().frame)
      throw FormatError(source, at + " is before frame " +
                                    std::to_string(file.frames.back().frame) +
                                    " (frames must ascend)");
    r.time_s = number(entry, "time_s", 0.0);
    r.ess_share = number(entry, "ess", 0.0);
    r.confidence = number(entry, "confidence", 0.0);
    r.views_used = static_cast<int>(number(entry, "views_used", 0));
    r.views_empty = static_cast<int>(number(entry, "views_empty", 0));
    r.anchored = entry.value("anchored", false);
    r.resampled = entry.value("resampled", false);
    const json pose = entry.value("pose", json());
    if (!pose.is_null()) {
      if (!pose.is_object() || !pose.contains("R") || !pose.contains("t_m"))
        throw FormatError(source,
                          at + ": \"pose\" must be null or an object with \"R\" and \"t_m\"");
      const json& rows = pose["R"];
      if (!rows.is_array() || rows.size() != 3)
        throw FormatError(source, at + ": \"R\" must be 3 rows of 3 numbers");
      Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
      for (int row = 0; row < 3; ++row) {
        finite_array(rows[row], 3, at + ": \"R\" row " + std::to_string(row));
        for (int col = 0; col < 3; ++col) t.linear()(row, col) = rows[row][col].get<double>();
      }
      finite_array(pose["t_m"], 3, at + ": \"t_m\"");
      for (int k = 0; k < 3; ++k) t.translation()(k) = pose["t_m"][k].get<double>();
      const double off =
          (t.linear() * t.linear().transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
      if (off > kMaxRotationDefect || t.linear().determinant() < 0) {
        std::ostringstream msg;
        msg << at << ": \"R\" is not a rotation (max |R R^T - I| = " << off
            << ", det = " << t.linear().determinant() << ")";
        throw FormatError(source, msg.str());
      }
      r.pose = t;
    }
    file.frames.push_back(r);
  }
  return file;
}

PolyData HeadProxyMesh(const HeadProxy& proxy, const Eigen::Isometry3d& pose, int frame,
                       double time_s) {
  constexpr int kAround = 24, kUp = 12;
  PolyData mesh;
  const Eigen::Matrix3d shape = proxy.axes * proxy.semi_axes_m.asDiagonal();
  // Poles first, then rings from top to bottom.
  const auto put = [&](const Eigen::Vector3d& unit) {
    mesh.points.push_back(pose * (proxy.centre_m + shape * unit));
  };
  put(Eigen::Vector3d(0, 0, 1));
  put(Eigen::Vector3d(0, 0, -1));
  for (int i = 1; i < kUp; ++i) {
    const double theta = M_PI * i / kUp;
    for (int j = 0; j < kAround; ++j) {
      const double phi = 2 * M_PI * j / kAround;
      put(Eigen::Vector3d(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                          std::cos(theta)));
    }
  }
  const auto ring = [&](int i, int j) { return 2 + (i - 1) * kAround + (j % kAround); };
  for (int j = 0; j < kAround; ++j) {
    mesh.triangles.push_back({0, ring(1, j), ring(1, j + 1)});
    mesh.triangles.push_back({1, ring(kUp - 1, j + 1), ring(kUp - 1, j)});
    for (int i = 1; i + 1 < kUp; ++i) {
      mesh.triangles.push_back({ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)});
      mesh.triangles.push_back({ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)});
    }
  }
  mesh.field_values = {{"frame", frame}, {"time_s", time_s}};
  return mesh;
}

}  // namespace hair4d
