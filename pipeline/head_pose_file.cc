#include "pipeline/head_pose_file.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/util/error.h"
#include "core/util/file_util.h"

namespace hair4d {
namespace {

using json = nlohmann::json;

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
  std::ifstream in(path);
  if (!in) throw IoError(path.string(), "cannot be read");
  json doc;
  try {
    doc = json::parse(in);
  } catch (const json::exception& e) {
    throw FormatError(path.string(), std::string("is not valid JSON: ") + e.what());
  }
  const std::string p = path.string();
  if (!doc.is_object() || doc.value("format", "") != "hair4d_head_pose")
    throw FormatError(p, "is not a head pose file (format hair4d_head_pose)");
  if (doc.value("version", 0) != 1)
    throw FormatError(
        p, "head pose file version " + doc.value("version", json(0)).dump() + ", expected 1");
  HeadPoseFile file;
  file.frame_rate_hz = doc.value("frame_rate_hz", 0.0);
  if (doc.contains("proxy") && doc["proxy"].is_object()) {
    const json& proxy = doc["proxy"];
    file.proxy.centre_m = VectorOf(proxy.value("centre_m", json()), p, "proxy.centre_m");
    file.proxy.axes = MatrixOf(proxy.value("axes", json()), p, "proxy.axes");
    file.proxy.semi_axes_m = VectorOf(proxy.value("semi_axes_m", json()), p, "proxy.semi_axes_m");
  }
  if (!doc.contains("frames") || !doc["frames"].is_array())
    throw FormatError(p, "has no \"frames\" array");
  for (const json& f : doc["frames"]) {
    if (!f.is_object() || !f.contains("frame") || !f["frame"].is_number_integer())
      throw FormatError(p, "has a frame entry without an integer \"frame\"");
    HeadPoseRecord r;
    r.frame = f["frame"].get<int>();
    const std::string what = "frame " + std::to_string(r.frame);
    r.time_s = f.value("time_s", 0.0);
    if (f.contains("pose") && !f["pose"].is_null()) {
      const json& pose = f["pose"];
      if (!pose.is_object()) throw FormatError(p, what + ": pose is not an object");
      Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
      t.linear() = MatrixOf(pose.value("R", json()), p, what + " R");
      t.translation() = VectorOf(pose.value("t_m", json()), p, what + " t_m");
      r.pose = t;
    }
    r.ess_share = f.value("ess", 0.0);
    r.confidence = f.value("confidence", 0.0);
    r.views_used = f.value("views_used", 0);
    r.views_empty = f.value("views_empty", 0);
    r.anchored = f.value("anchored", false);
    r.resampled = f.value("resampled", false);
    if (!file.frames.empty() && r.frame <= file.frames.back().frame)
      throw FormatError(p,
                        what + " is not after frame " + std::to_string(file.frames.back().frame));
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
