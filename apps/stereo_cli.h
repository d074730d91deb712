// Command-line options of the per-frame core, shared by `hair4d reconstruct`
// and `hair4d run`, and the frame loop that writes depth maps, orientation
// fields and per-frame meshes (with resume through run.json).
#pragma once

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "apps/command.h"
#include "apps/run_journal.h"
#include "core/io/capture_reader.h"
#include "core/mesh/depth_mesh.h"
#include "core/stereo/frame_stereo.h"
#include "core/stereo/support_views.h"
#include "temporal/label_propagation.h"

namespace hair4d::apps {

struct StereoArgs {
  std::string reference;         // camera name; empty = first camera
  bool all_references = false;
  bool save_orientation = false;
  std::string data_term = "blend";        // orientation | ncc | blend
  double ncc_weight = FrameStereoOptions{}.ncc_weight;          // w of the blend
  int ncc_radius = DefaultFrameNcc().window_radius_px;          // NCC window half-size, px
  std::string aggregation = "none";       // guided | box | none
  std::string optimizer = "mrf";          // mrf | wta
  int levels = 3;
  int max_labels = LabelRangeOptions{}.max_labels;  // cap on the depth labels N_d
  int orientations = 180;
  double orientation_smoothing = DefaultFrameOrientation().smoothing_sigma_px;  // σ, px; 0 = off
  // σ of SmoothOrientationField on the written orientation fields (--save-orientation), px;
  // 0 = write the matching field as it is.
  double orientation_output_smoothing = 3.0;
  bool no_refine = false;
  std::string depth_range;                // "MIN:MAX" metres, empty = visual hull
  double lambda = DefaultFrameMrf().lambda;
  int aggregation_radius = DefaultFrameAggregation().radius_px;       // guided/box half-size, px
  double epipolar_eta = OrientationCostOptions{}.epipolar_eta;  // η of the pair weight
  // Label propagation (ALGORITHM.md §8.1): frame t searches a band around frame t−1's
  // depth map (read back from OUT), warped by optical flow of the reference view.
  bool no_propagation = false;
  double max_speed = LabelPropagationOptions{}.max_speed_m_per_s;      // m/s
  double temporal_weight = LabelPropagationOptions{}.temporal_weight;  // λ_t per label
  int key_frame_interval = 0;  // full label range every N frames (frame % N == 0); 0 = never
  bool no_flow = false;        // predict from the previous depth at the same pixel
  // View-support test of the clean-up (core/stereo/view_support.h).
  bool view_support = ViewSupportOptions{}.enabled;
  double view_support_max_cost = ViewSupportOptions{}.max_view_cost.value_or(0.5);  // c_j units
  bool view_support_mask_only = false;  // mask test only, no cost threshold
  int view_support_min_views = ViewSupportOptions{}.min_views;
  // Depth-ordering check (view_support.h), mm; 0 = off. Against the other reference
  // views' maps with --all-references, else against support maps (support_views.h).
  double free_space_gap_mm = 60.0;
  int free_space_min_views = FreeSpaceOptions{}.min_violated_views;
  // The occlusion test (view_support.h, CheckOcclusion), mm; 0 = off. With label
  // propagation, occluded predictions get a band widened to the hiding surface
  // (research); the check drops occluded pixels from the output.
  double occlusion_research_gap_mm = 1e3 * OcclusionOptions{}.min_gap_m;
  double occlusion_check_gap_mm = 0.0;
  int occlusion_min_views = OcclusionOptions{}.min_views;
  // Whether a depth-ordering test is on (they share the maps they test against).
  bool depth_ordering() const {
    return free_space_gap_mm > 0 || occlusion_check_gap_mm > 0 ||
           (occlusion_research_gap_mm > 0 && !no_propagation);
  }
  int support_level = SupportViewOptions{}.level;  // support maps at 1/2^level resolution
  int support_interval = SupportViewOptions{}.solve_interval;  // frames between solves of a support map
  int threads = 2;
};

// Registers the stereo options on `app`.
void AddStereoOptions(CLI::App* app, StereoArgs* args);

// The options in force (throws OptionsError naming the command-line option).
FrameStereoOptions MakeStereoOptions(const StereoArgs& args);
nlohmann::json StereoArgsJson(const StereoArgs& args);

// Frame loop of the per-frame core: reads a frame, reconstructs each reference
// view, writes depth/<cam>/<frame>.exr, meshes/<frame>.vtp and, when asked,
// orientation/<cam>/<frame>.exr + .png, all atomically.
class ReconstructionWriter {
 public:
  ReconstructionWriter(CaptureReader* capture, const std::filesystem::path& out,
                       const StereoArgs& args);

  const std::vector<int>& references() const { return references_; }
  // Output files of a frame (to decide whether it is finished).
  std::vector<std::filesystem::path> Outputs(int frame) const;
  std::filesystem::path DepthPath(int reference, int frame) const;
  std::filesystem::path MeshPath(int frame) const;
  // support/<cam>/<frame>.exr: the support map of camera `camera` (depth-ordering
  // checks with one reference view; support_views.h).
  std::filesystem::path SupportPath(int camera, int frame) const;
  // unchecked/<cam>/<frame>.exr: reference view `reference`'s depth map before the
  // depth-ordering checks, which the next frame's prediction starts from.
  std::filesystem::path UncheckedPath(int reference, int frame) const;
  // The map frame `frame` + 1 predicts from: UncheckedPath with a depth-ordering check
  // on, else DepthPath.
  std::filesystem::path PredictionSourcePath(int reference, int frame) const;

  struct FrameResult {
    std::vector<DepthMap> depth;  // one per reference
    PolyData mesh;
    nlohmann::json figures;       // for run.json
    std::vector<std::string> warnings;
    FrameSet frames;              // the capture's images (and masks) of the frame
  };
  // Reconstructs `frame` and writes its outputs. With propagation on, the
  // prediction comes from frame − 1's depth map in OUT when it exists (the file,
  // not memory, so a resumed run predicts exactly as the first one did).
  FrameResult Process(int frame);

 private:
  // The support maps of `frame` (one per camera but the reference, rig order),
  // propagated from frame − 1's support maps in OUT when `propagate` and they exist;
  // written to SupportPath. `solved` gets the names of the cameras whose maps were
  // solved; the others were carried forward (SupportViewOptions::solve_interval).
  std::vector<DepthMap> SupportMaps(int frame, const std::vector<cv::Mat>& images, bool propagate,
                                    nlohmann::json* solved);

  CaptureReader* capture_;
  std::filesystem::path out_;
  StereoArgs args_;
  std::vector<int> references_;
  DepthMeshOptions mesh_options_;
  std::unique_ptr<FrameStereo> stereo_;
  std::unique_ptr<SupportViews> support_;  // depth-ordering checks with one reference view
  OcclusionOptions occlusion_research_;    // --occlusion-research (min_gap_m when on)
  OcclusionOptions occlusion_check_;       // --occlusion-check (min_gap_m when on)
  DepthWarpOptions warp_options_;          // the reference views' predictions
  DepthWarpOptions support_warp_options_;  // the support maps' predictions
  int previous_frame_ = -1;             // frame whose images previous_images_ holds
  std::vector<cv::Mat> previous_images_;
};

// Reads a depth map written by ReconstructionWriter back into a DepthMap
// (camera from the rig; labels from the header range).
DepthMap ReadDepthMapForCamera(const std::filesystem::path& path, const Camera& camera);

}  // namespace hair4d::apps
