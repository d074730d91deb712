// The per-frame pipeline: one frame's images and what the previous frame left in, the
// frame's maps, mesh and figures out. No file I/O: output_folder.h reads and writes.
//
// Steps, for frame t (ReconstructOptions says which run):
//   1. orientation pyramids of every view (FrameStereo::SetFrame);
//   2. with one reference view and a depth-ordering test: support maps of the other
//      cameras (support_maps.h), each predicted from its frame t−1 map;
//   3. per reference view: the prediction (frame t−1's map warped by optical flow,
//      temporal/depth_warp.h), its band widened where support maps hide it
//      (WidenOccludedPrediction), then FrameStereo::Reconstruct;
//   4. the depth-ordering tests (CheckFreeSpace, CheckOcclusion) against the support
//      maps or the other reference views' maps; the maps before them are kept, since
//      the next frame predicts from those (a dropped pixel still holds the depth its
//      matches found; docs/DEFAULTS.md);
//   5. 3D strand directions of each checked map (strand_direction.h), from every view's
//      level-0 field averaged with σ = direction_smoothing_sigma_px;
//   6. the oriented points: the reference's pixels with a direction, or with several
//      reference views the consistency check and fusion of line_fusion.h;
//   7. the per-frame surface: the union of the reference views' depth meshes.
// Depth = z along each camera's optical axis, metres.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/geometry/rig.h"
#include "core/io/capture_reader.h"
#include "core/io/vtk_polydata.h"
#include "core/mesh/depth_mesh.h"
#include "core/stereo/frame_stereo.h"
#include "core/stereo/line_fusion.h"
#include "core/stereo/strand_direction.h"
#include "core/stereo/support_maps.h"
#include "pipeline/options.h"

namespace hair4d {

// What frame t + 1 needs of frame t: its images and the maps it predicts from.
struct FrameState {
  int frame = -1;               // -1: no state (the first frame of a run, or none on disk)
  std::vector<cv::Mat> images;  // the capture's images of `frame`, rig order
  // Per reference view (FramePipeline::references() order): the depth the next frame
  // predicts from (before the depth-ordering tests when they run), CV_32F; empty = none.
  std::vector<cv::Mat> prediction_depth_m;
  // Per camera (rig order): its support map, at the support maps' resolution; empty =
  // none (always empty for the first reference view).
  std::vector<cv::Mat> support_depth_m;

  bool empty() const { return frame < 0; }
};

// One frame's outputs.
struct FrameResult {
  int frame = 0;
  std::vector<DepthMap> depth;      // per reference view, after the clean-up
  std::vector<DepthMap> unchecked;  // per reference view before the depth-ordering tests;
                                    // empty when none runs
  // Per camera but the first reference (rig order) when support maps are made, else empty.
  std::vector<DepthMap> support;
  // Per reference view when ReconstructOptions::save_orientation: the fields to write,
  // one per pyramid level (averaged as orientation_output_smoothing_sigma_px says).
  std::vector<std::vector<OrientationField>> orientation;
  // Per reference view when ReconstructOptions::directions: the 3D strand directions of
  // its checked depth map (strand_direction.h).
  std::vector<StrandDirectionMap> directions;
  // With directions: the oriented points of the frame, world frame: one reference view's
  // pixels with a direction, or with several the consistent pixels fused (line_fusion.h).
  OrientedPoints points;
  PolyData mesh;           // union of the reference views' depth meshes
  nlohmann::json figures;  // for run.json: "seconds", "views", mesh size, ...
  std::vector<std::string> warnings;
  FrameSet frames;  // the images and masks the frame was made from
};

class FramePipeline {
 public:
  // Validates `options` (with its thread counts set, PipelineOptions::ReconstructWithThreads)
  // and resolves the reference views; throws OptionsError naming --reference for a camera
  // that is not in `rig`.
  FramePipeline(const Rig& rig, const ReconstructOptions& options);
  ~FramePipeline();

  const Rig& rig() const { return rig_; }
  const ReconstructOptions& options() const { return options_; }
  // Camera indices of the reference views, rig order; the first is the template's.
  const std::vector<int>& references() const { return references_; }
  // The rig of the support maps (downsampled cameras); null when none are made.
  const Rig* support_rig() const;
  // Whether `frame` predicts from frame − 1 (propagation on, not a key-frame).
  bool Propagates(int frame) const;

  // Reconstructs frame `frames.frame`. `previous` is frame − 1's state, or empty.
  FrameResult Process(FrameSet frames, const FrameState& previous);
  // The state the next frame needs of `result`.
  FrameState NextState(const FrameResult& result) const;

 private:
  std::vector<DepthMap> MakeSupportMaps(int frame, const std::vector<cv::Mat>& images,
                                        const FrameState& previous, bool propagate,
                                        nlohmann::json* solved);

  Rig rig_;
  ReconstructOptions options_;
  std::vector<int> references_;
  DepthMeshOptions mesh_options_;
  std::unique_ptr<FrameStereo> stereo_;
  std::unique_ptr<SupportMaps> support_;  // one reference view with a depth-ordering test
  DepthWarpOptions support_warp_;         // the support maps' predictions
};

}  // namespace hair4d
