// Every path under a reconstruction folder OUT, and the only code that reads or writes
// them (docs/FORMATS.md):
//   depth/<cam>/NNNNNN.exr        reference views' depth maps (after the clean-up)
//   unchecked/<cam>/NNNNNN.exr    the same before the depth-ordering tests (the next
//                                 frame predicts from them); only when a test runs
//   support/<cam>/NNNNNN.exr      support maps of the other cameras (one reference view)
//   orientation/<cam>/NNNNNN.exr  (+ _l1, _l2 levels, .png preview) with --save-orientation
//   meshes/NNNNNN.vtp             per-frame surface
//   direction/<cam>/NNNNNN.exr    strand-level stereo: world tangents of a reference view
//   points/NNNNNN.vtp, points/points.pvd   strand-level stereo: fused oriented points
//   sequence/hair_NNNNNN.vtp, sequence/hair.pvd, sequence/tracker_state.bin
//   strands/strands_NNNNNN.vtp, strands/strands.pvd, strands/strands.usd   hair strands
//   run.json, track.json, eval.json, eval/<cam>/NNNNNN_*_error.png (hair4d eval)
// Each file is written atomically (temporary name, then rename), so a killed run leaves
// only complete files; a frame's previous state is read back once, when a run resumes.
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/geometry/rig.h"
#include "core/io/vtk_polydata.h"
#include "core/stereo/depth_map.h"
#include "core/stereo/line_fusion.h"
#include "core/strands/strand_set.h"
#include "pipeline/frame_pipeline.h"

namespace hair4d {

class OutputFolder {
 public:
  OutputFolder(std::filesystem::path out, Rig rig);

  const std::filesystem::path& path() const { return out_; }
  const Rig& rig() const { return rig_; }

  std::filesystem::path DepthPath(int camera, int frame) const;
  std::filesystem::path UncheckedPath(int camera, int frame) const;
  std::filesystem::path SupportPath(int camera, int frame) const;
  // Level 0: orientation/<cam>/NNNNNN.exr, level l > 0: NNNNNN_l<l>.exr.
  std::filesystem::path OrientationPath(int camera, int frame, int level = 0) const;
  std::filesystem::path OrientationPreviewPath(int camera, int frame) const;
  std::filesystem::path MeshPath(int frame) const;
  std::filesystem::path DirectionPath(int camera, int frame) const;
  std::filesystem::path PointsPath(int frame) const;
  std::filesystem::path PointsPvdPath() const;
  std::filesystem::path StrandsPath(int frame) const;
  std::filesystem::path StrandsPvdPath() const;
  std::filesystem::path StrandsUsdPath() const;
  // Frames (ascending) with a points/NNNNNN.vtp file.
  std::vector<int> PointFramesOnDisk() const;
  // Frames (ascending) with a strands/strands_NNNNNN.vtp file.
  std::vector<int> StrandFramesOnDisk() const;
  std::filesystem::path SequenceFramePath(int frame) const;
  std::filesystem::path PvdPath() const;
  std::filesystem::path SequenceStatePath() const;
  std::filesystem::path ReportPath(const std::string& name) const;  // OUT/<name>

  // Cameras (rig order) that have a depth/<cam>/ folder.
  std::vector<int> ReferencesOnDisk() const;

  // ---- the per-frame pipeline
  // The files frame `frame` writes (all exist = the frame is finished).
  std::vector<std::filesystem::path> FrameOutputs(const FramePipeline& pipeline, int frame) const;
  // Writes every output of `result`; returns the seconds it took.
  double WriteFrame(const FramePipeline& pipeline, const FrameResult& result) const;
  // Frame `frame`'s state as an earlier run left it: empty when no reference view has a
  // map to predict from; else its maps and `read_images(frame)`.
  FrameState ReadState(const FramePipeline& pipeline, int frame,
                       const std::function<std::vector<cv::Mat>(int)>& read_images) const;
  // depth/<cam>/NNNNNN.exr of each camera of `cameras`, checked against the rig.
  std::vector<DepthMap> ReadDepthMaps(const std::vector<int>& cameras, int frame) const;
  PolyData ReadMesh(int frame) const;

  // ---- the strand-level stereo
  // direction/<cam>/NNNNNN.exr of `camera` (CV_32FC3 world tangents, NaN invalid), with
  // the camera's attributes in the header.
  void WriteDirection(int camera, int frame, const cv::Mat& direction) const;
  // The same, read back; MismatchError naming the file when its size is not the camera's.
  cv::Mat ReadDirection(int camera, int frame) const;
  // points/NNNNNN.vtp (core/mesh/oriented_points.h), at frame / frame_rate_hz seconds.
  void WritePoints(int frame, const OrientedPoints& points) const;
  OrientedPoints ReadPoints(int frame) const;
  // points/points.pvd listing the points files of `frames`, at frame / frame_rate_hz seconds.
  void WritePointsPvd(const std::vector<int>& frames) const;

  // ---- the strands
  // strands/strands_NNNNNN.vtp (core/strands/strand_set.h); `set.frame` names the file.
  void WriteStrands(const StrandSet& set) const;
  StrandSet ReadStrands(int frame) const;
  // strands/strands.pvd listing `frames`, at frame / frame_rate_hz seconds.
  void WriteStrandsPvd(const std::vector<int>& frames) const;
  // ---- the sequence
  void WriteSequenceFrame(int frame, const PolyData& mesh) const;
  // sequence/hair.pvd listing `frames`, at frame / frame_rate_hz seconds.
  void WritePvd(const std::vector<int>& frames) const;
  std::optional<std::string> ReadSequenceState() const;
  void WriteSequenceState(const std::string& bytes) const;

 private:
  std::filesystem::path CameraFrame(const std::string& folder, int camera, int frame) const;

  std::filesystem::path out_;
  Rig rig_;
};

// The capture folder that OUT/run.json (written by `hair4d reconstruct` or `run`) names.
// Throws IoError naming run.json when it is missing (`missing_hint` says what to do then),
// FormatError when it is malformed or names no capture.
std::filesystem::path CaptureOfOutput(const std::filesystem::path& out,
                                      const std::string& missing_hint);

// Reads a depth map that hair4d wrote for `camera`: the camera from the rig, the label
// range from the header. Throws MismatchError naming `path` when the sizes differ.
DepthMap ReadDepthMapForCamera(const std::filesystem::path& path, const Camera& camera);

}  // namespace hair4d
