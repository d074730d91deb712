// The sequence pipeline: each frame's depth maps and surface in, the tracked template out,
// one frame at a time (ALGORITHM.md §8.2–8.4). It owns the tracking policy around
// SequenceTracker:
//   - fitting targets: every reference view's depth samples (DepthSampleOptions);
//   - the template: the first reference view's surface unless template_all_views (the
//     union of several views' meshes holds each hair region once per view that sees it);
//   - image tracks (temporal/image_tracks.h) of the template's vertices from frame t−1,
//     re-tracked from an anchor frame that moves when fewer than anchor_refresh of the
//     rays re-track from it; the grey images of t−1 and of the anchor are cached;
//   - TrajectoryFilter over ±radius frames, so a frame is released a few frames later;
//   - velocities (m/s) from the previous released frame of the same topology.
// Its whole state is one versioned byte string (SaveState / LoadState), so a killed run
// resumes with the same outputs. No file I/O: images come through a FrameReader, the
// released frames go to the caller, who writes them (output_folder.h).
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/io/capture_reader.h"
#include "core/io/vtk_polydata.h"
#include "core/stereo/depth_map.h"
#include "pipeline/options.h"
#include "temporal/head_tracker.h"

namespace hair4d {

// The capture's images and masks of a frame.
using FrameReader = std::function<FrameSet(int frame)>;

// A tracked frame ready to write: sequence/hair_NNNNNN.vtp (point data vertex_id, normal,
// confidence, velocity in m/s; field data frame, time_s, key_frame, segment).
struct SequenceFrame {
  int frame = 0;
  PolyData mesh;
};

class SequencePipeline {
 public:
  // `options` with its thread count set (PipelineOptions::TrackWithThreads). `read_frame`
  // gives the images for image tracks; without it (or with options.image_tracks off) the
  // fit uses the depth only.
  SequencePipeline(const TrackOptions& options, const Rig& rig, FrameReader read_frame);

  // Tracks `given`, built on frame `given_frame` of the same capture (ReadTemplateFile),
  // instead of a template built on the first frame, which registers it
  // (SequenceTracker::StartFrom) helped by image tracks of its vertices from `given_frame`'s
  // images, the image tracks' first anchor. Call before the first Process, or after a LoadState
  // whose tracker has not registered it yet (registered()). With head poses given
  // (SetHeadPoses, before this call) that have a pose at `given_frame`, the registration
  // starts from the head's motion since then and the head anchor comes from the template.
  void StartFrom(const TemplateMesh& given, int given_frame);
  bool registered() const { return tracker_.key_frames() > 0; }
  // The template the first frame of a run would build from its depth maps and surface (what
  // `hair4d template` writes); empty when the frame has no surface.
  TemplateMesh BuildTemplateFor(const std::vector<DepthMap>& depths, const PolyData& mesh) const;

  // The head's pose (world_from_head) at a frame, or nullopt; with options.tracker.head_prior
  // the motion between the last tracked frame's pose and this frame's moves the prediction.
  using HeadPoses = std::function<std::optional<Eigen::Isometry3d>(int frame)>;
  void SetHeadPoses(HeadPoses poses) { head_poses_ = std::move(poses); }

  // Last frame fed to the tracker (by this run or the one whose state was loaded).
  std::optional<int> last_frame() const { return last_frame_; }
  // Frames released so far, in order (what sequence/hair.pvd lists).
  const std::vector<int>& released_frames() const { return released_; }
  int key_frames() const;

  struct Step {
    nlohmann::json figures;               // for run.json / track.json
    std::vector<SequenceFrame> released;  // frames the trajectory filter let go
    std::optional<HeadStep> head;         // the head pose of the frame, with options.head_pose
  };
  // The head tracker's proxy (with options.head_pose, once it has started), else nullptr.
  const HeadProxy* head_proxy() const {
    return head_ && head_->started() ? &head_->proxy() : nullptr;
  }
  // Tracks `frame` (increasing order). `depths`: every reference view's depth map (the
  // pixels it marks hidden are left out: the tracker fits the outer layer);
  // `mesh`: the frame's surface over them; `frames`: the frame's images when the caller
  // has them (else read_frame is asked).
  Step Process(int frame, const std::vector<DepthMap>& depths, const PolyData& mesh,
               const FrameSet* frames = nullptr);
  // The frames the filter still holds, at the end of the sequence.
  std::vector<SequenceFrame> Finish();

  // The whole state after the last Process / Finish. LoadState throws FormatError naming
  // `source` for another format version or corrupt bytes.
  std::string SaveState() const;
  void LoadState(const std::string& bytes, const std::string& source);

 private:
  struct GreyFrame {
    int frame = -1;
    std::vector<cv::Mat> grey, masks;
  };
  GreyFrame Grey(int frame, const FrameSet* frames) const;
  std::vector<RayConstraint> ImageTracks(int frame, const FrameSet* frames, nlohmann::json* figures,
                                         ImageTrackSummary* summary);
  SequenceFrame Release(const TrackedFrame& frame);
  // The surface a template is built from: the first reference view's mesh unless
  // template_all_views (then `mesh`, over every view).
  PolyData TemplateSurface(const std::vector<DepthMap>& depths, const PolyData& mesh) const;

  TrackOptions options_;
  Rig rig_;
  FrameReader read_frame_;
  bool image_tracks_;
  SequenceTracker tracker_;
  TrajectoryFilter filter_;
  GreyFrame previous_grey_;  // the last frame's, for the next frame's image tracks
  GreyFrame anchor_grey_;    // the anchor frame's
  int anchor_frame_ = -1;    // -1: none yet
  int given_frame_ = -1;     // StartFrom's template frame; -1: none
  std::vector<Eigen::Vector3d> anchor_vertices_;  // the template's smooth vertices there
  std::optional<int> last_frame_;
  std::vector<int> released_;
  TrackedFrame last_released_;  // for velocities
  HeadPoses head_poses_;
  std::optional<HeadTracker> head_;                  // with options.head_pose
  std::optional<Eigen::Isometry3d> last_head_pose_;  // its pose at last_frame_
};

}  // namespace hair4d
