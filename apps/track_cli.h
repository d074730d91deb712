// The temporal stage shared by `hair4d track` and `hair4d run`: feeds each
// frame's depth maps and mesh to the sequence tracker and the trajectory
// filter, writes sequence/hair_<frame>.vtp and sequence/hair.pvd, and keeps a
// resume state (sequence/tracker_state.bin) so that a killed run continues with
// the same outputs as an uninterrupted one.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "apps/command.h"
#include "core/io/capture_reader.h"
#include "core/io/vtk_polydata.h"
#include "core/stereo/depth_map.h"
#include "temporal/depth_samples.h"
#include "temporal/image_tracks.h"
#include "temporal/sequence_tracker.h"
#include "temporal/trajectory_filter.h"

namespace hair4d::apps {

struct TrackArgs {
  // 20 mm, not DeformationGraphOptions' (and ALGORITHM.md's) 10 mm: on the 10-frame 640x480
  // captures of docs/BENCHMARKS.md it tracks 1.4-1.7x faster (back rig 3.01 -> 1.77 s/frame)
  // with lower jitter and the same mesh accuracy and displacement error (within 2%).
  double node_spacing_m = 0.02;
  double template_edge_m = 0.002;
  int filter_radius = 4;  // TrajectoryFilterOptions::radius_frames
  int sample_stride = 2;
  int threads = 2;
  bool image_tracks = true;   // viewing rays from Lucas-Kanade tracks of the vertices
  bool key_anchor = true;     // re-track from an anchor frame against drift
  double ray_weight = 10.0;   // NonRigidFitOptions::ray_weight
  int ray_stride = 6;         // ImageTrackOptions::vertex_stride
  double multiview_px = 1.0;      // ImageTrackOptions::max_multiview_px (0 = off)
  double key_agreement_px = 1.5;  // ImageTrackOptions::max_key_disagreement_px
  // The anchor frame of the image tracks moves to the current frame when
  // fewer than this share of its rays could be re-tracked from the anchor
  // (0 = never: the first tracked frame anchors the whole sequence).
  double anchor_refresh = 0.5;
  // With several reference views (--all-references): build the template from
  // all their depth meshes, not from the first reference view's only. Every
  // view's depth is a fitting target either way.
  bool template_all_views = false;
  double unmatched_margin = 0.1;  // SequenceTrackerOptions::keyframe_unmatched_margin
  double detail_smoothing = 0.1;   // SequenceTrackerOptions::detail_smoothing
  int tracked_stages = 2;          // SequenceTrackerOptions::tracked_stages
  // NonRigidFitOptions::fit_vertex_stride: 16, not its 2. With 20 mm nodes a node
  // still has ~7 depth residuals besides its rays, and the lighter depth term
  // lets the rays hold the hair that the depth maps' outliers pull off: on the
  // 20-frame captures of docs/BENCHMARKS.md the displacement error falls from
  // 5.72 / 5.59 mm (front / back, stride 2) to 3.64 / 4.87 mm, jitter 0.112 /
  // 0.125 -> 0.083 / 0.072 mm, at the same mesh accuracy, and the fit is 2x faster.
  int fit_stride = 16;
};

void AddTrackOptions(CLI::App* app, TrackArgs* args);
nlohmann::json TrackArgsJson(const TrackArgs& args);

class SequenceWriter {
 public:
  // `out`: the folder that gets sequence/. Restores the resume state when one
  // exists (throws FormatError naming it when it is corrupt). `capture` (may
  // be null: no image tracks) gives the images for image tracks; it must
  // outlive the writer.
  SequenceWriter(const std::filesystem::path& out, double frame_rate_hz, const TrackArgs& args,
                 CaptureReader* capture);

  // Last frame fed to the tracker by an earlier run, if any.
  std::optional<int> last_tracked_frame() const { return last_frame_; }

  // Tracks `frame` (frames must come in increasing order) and writes every
  // frame the filter releases. `frames`: the capture's images of `frame` when
  // the caller has them (else they are read from the capture). Returns
  // figures for the run report.
  // `mesh` is the frame's surface over every reference view (meshes/<frame>.vtp);
  // a template is built from it, or from depths[0] alone (see
  // TrackArgs::template_all_views).
  nlohmann::json Process(int frame, const std::vector<DepthMap>& depths, const PolyData& mesh,
                         const FrameSet* frames = nullptr);
  // Writes the frames still held by the filter and the final .pvd.
  void Finish();

  std::filesystem::path FramePath(int frame) const;
  std::filesystem::path PvdPath() const;
  int key_frames() const { return tracker_.key_frames(); }

 private:
  void Emit(const TrackedFrame& frame);
  void SaveState() const;
  // Grey images and masks of `frame`, from `frames` or read from the capture.
  struct GreyFrame {
    int frame = -1;
    std::vector<cv::Mat> grey, masks;
  };
  GreyFrame ReadGrey(int frame, const FrameSet* frames) const;
  // Rays of the template into `frame`; `summary` (not null) gets the counts.
  std::vector<RayConstraint> ImageTracks(int frame, const FrameSet* frames, nlohmann::json* figures,
                                         ImageTrackSummary* summary);

  std::filesystem::path dir_;
  double frame_rate_hz_;
  SequenceTracker tracker_;
  TrajectoryFilter filter_;
  DepthSampleOptions sample_options_;
  CaptureReader* capture_;
  bool image_tracks_;
  bool key_anchor_;
  bool template_all_views_;
  ImageTrackOptions track_options_;
  GreyFrame previous_grey_;  // the last frame's, for the next frame's image tracks
  GreyFrame key_grey_;       // the anchor frame's, to anchor the image tracks
  double anchor_refresh_;
  int anchor_frame_ = -1;                       // -1: none yet
  std::vector<Eigen::Vector3d> anchor_vertices_;  // template (smooth) vertices there
  std::optional<int> last_frame_;
  std::vector<PvdEntry> entries_;
  TrackedFrame last_written_;  // for velocities
};

}  // namespace hair4d::apps
