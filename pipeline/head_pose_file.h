// OUT/head/: the head pose through a sequence (temporal/head_tracker.h), as files.
//   head/head_pose.json   {"format": "hair4d_head_pose", "version": 1, "frame_rate_hz",
//                         "proxy": {"centre_m", "axes" (3 rows of the columns' matrix),
//                         "semi_axes_m"}, "frames": [{"frame", "time_s", "pose": {"R": 3
//                         rows, "t_m"} or null, "ess", "confidence", "views_used",
//                         "views_empty", "anchored", "resampled"}, ...]}, frames ascending.
//                         pose = world_from_head: X_world = R · X_head + t; the head frame's
//                         origin is the proxy's centre at the first frame, its axes the
//                         world's there (so R is the head's rotation since that frame).
//   head/head_NNNNNN.vtp  the proxy ellipsoid moved by the frame's pose (ParaView)
//   head/head.pvd         the .vtp files as a time series
// Written atomically; head_pose.json is rewritten after every frame.
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <optional>
#include <vector>

#include "core/io/vtk_polydata.h"
#include "temporal/head_tracker.h"

namespace hair4d {

struct HeadPoseRecord {
  int frame = 0;
  double time_s = 0.0;
  std::optional<Eigen::Isometry3d> pose;  // world_from_head
  double ess_share = 0.0;
  double confidence = 0.0;
  int views_used = 0;
  int views_empty = 0;
  bool anchored = false;
  bool resampled = false;
};

struct HeadPoseFile {
  double frame_rate_hz = 0.0;
  HeadProxy proxy;
  std::vector<HeadPoseRecord> frames;  // ascending

  // The record of `frame`, or nullptr.
  const HeadPoseRecord* Find(int frame) const;
  // Inserts or replaces the record of its frame, keeping the order.
  void Put(const HeadPoseRecord& record);
};

HeadPoseRecord RecordOfStep(const HeadStep& step, double frame_rate_hz);

void WriteHeadPoseFile(const std::filesystem::path& path, const HeadPoseFile& file);
// Throws IoError when missing, FormatError naming `path` when it is not such a file.
HeadPoseFile ReadHeadPoseFile(const std::filesystem::path& path);

// The proxy ellipsoid (a UV sphere of 24 × 12 quads, as triangles) moved by `pose`, with
// field data frame, time_s.
PolyData HeadProxyMesh(const HeadProxy& proxy, const Eigen::Isometry3d& pose, int frame,
                       double time_s);

}  // namespace hair4d
