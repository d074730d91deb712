// Options of hair4d's two pipelines beyond their core stages: for one frame, which views
// are references, label propagation, the depth-ordering tests and their support maps, and
// what is written; for the sequence, the tracking policy. A knob's default is the field's
// initialiser, here or in the core struct the field belongs to, and nowhere else:
// `hair4d run` with no flags is these structs as they are. ReconstructOptionTable and
// TrackOptionTable give every knob its one name (flag and run.json key, option_table.h).
// Metres, seconds, radians; docs/DEFAULTS.md says why each non-obvious default is what it is.
#pragma once

#include <string>

#include "core/stereo/depth_ordering.h"
#include "core/stereo/frame_stereo.h"
#include "core/stereo/line_fusion.h"
#include "core/stereo/strand_direction.h"
#include "core/stereo/support_maps.h"
#include "core/stereo/view_support.h"
#include "pipeline/option_table.h"
#include "temporal/depth_samples.h"
#include "temporal/depth_warp.h"
#include "temporal/head_tracker.h"
#include "temporal/image_tracks.h"
#include "temporal/sequence_tracker.h"
#include "temporal/strand_tracker.h"
#include "temporal/trajectory_filter.h"

namespace hair4d {

// One frame: FrameStereo on each reference view, then the depth-ordering tests against
// the other views (view_support.h), and the outputs.
struct ReconstructOptions {
  FrameStereoOptions stereo;
  std::string reference;        // reference camera's name; empty = the first in rig.json
  bool all_references = false;  // every camera is a reference view
  // Label propagation (ALGORITHM.md §8.1): frame t searches a band around frame t−1's
  // depth warped by optical flow (`warp`); the first frame and key-frames search all labels.
  bool propagation = true;
  int key_frame_interval = 0;  // full label range when frame % N == 0; 0 = frame 0 only; >= 0
  // The reference views' prediction; the support maps' uses the same options with
  // flow_level 0, since their images are at 1/2^support.level already.
  DepthWarpOptions warp;
  // Depth ordering against the other views (depth_ordering.h): the other reference views'
  // maps with all_references, else support maps of the other cameras (support_maps.h).
  bool free_space_check = true;  // drop pixels in front of another view's surface
  FreeSpaceOptions free_space;
  bool occlusion_widening = true;  // with propagation: widen an occluded prediction's band
  bool occlusion_check = false;    // drop pixels another view's surface hides
  OcclusionOptions occlusion;      // both occlusion tests
  // The mesh (meshes/, the tracker's template) leaves out the pixels that
  // surface_occlusion_min_views other views' surfaces hide by surface_occlusion_min_gap_m
  // and that lie surface_occlusion_own_gap_m behind their own map's near envelope
  // (BehindOwnEnvelope): the outer layer of the hair. The depth maps (which mark them
  // `hidden`) and the points keep them. Runs with the depth-ordering tests.
  bool surface_occlusion_check = true;
  int surface_occlusion_min_views = 1;        // hiding views a mesh pixel needs; [1, 16]
  double surface_occlusion_min_gap_m = 0.02;  // how far in front they hide it, m; > 0
  double surface_occlusion_own_gap_m = 0.01;  // behind the own map's envelope, m; 0 = no test
  SupportMapOptions support;
  bool save_orientation = false;  // write orientation/<cam>/<frame>.exr (+ levels, .png)
  // σ of SmoothOrientationField (confidence = coherence) on the written fields, pixels;
  // 0 = write the matching field; else [0.5, 16].
  double orientation_output_smoothing_sigma_px = 3.0;
  // 3D strand directions of every reference map (strand_direction.h): direction/<cam>/,
  // and the oriented points' directions.
  bool directions = true;
  StrandDirectionOptions direction;
  // σ of SmoothOrientationField (confidence = coherence) on the fields the directions are
  // solved from, pixels; [0.5, 16].
  double direction_smoothing_sigma_px = 3.0;
  // With all_references: the consistency check of the fused oriented points
  // (points/<frame>.vtp, line_fusion.h). One reference view's points are its own pixels.
  LineConsistencyOptions fusion;

  // Whether any depth-ordering test runs (they share the maps they test against).
  bool DepthOrdering() const {
    return free_space_check || occlusion_check || (occlusion_widening && propagation);
  }
  // Whether support maps are made: a depth-ordering test with one reference view.
  bool UsesSupportMaps() const { return DepthOrdering() && !all_references; }
  // Throws OptionsError naming the field ("ReconstructOptions.<field>" or a stage's).
  void Validate() const;
};

// The sequence: SequenceTracker fitted to each frame's depth samples and image tracks,
// then TrajectoryFilter, as SequencePipeline (sequence_pipeline.h) runs them.
struct TrackOptions {
  SequenceTrackerOptions tracker;
  TrajectoryFilterOptions filter;
  DepthSampleOptions samples;  // depth pixels that are fitting targets
  bool image_tracks = true;    // viewing rays from Lucas–Kanade tracks of the vertices
  ImageTrackOptions tracks;
  bool key_anchor = true;  // re-track from an anchor frame against drift
  // The anchor moves to the current frame when fewer than this share of its rays
  // re-track from it; 0 = never; [0, 1].
  double anchor_refresh = 0.5;
  // With several reference views: the template from all their meshes, not the first
  // view's only (every view's depth is a fitting target either way).
  bool template_all_views = false;
  bool head_pose =
      true;  // track the head pose beside the hair (OUT/head/, temporal/head_tracker.h)
  HeadTrackerOptions head;  // the head pose (`hair4d head`, and `run`/`track` with head_pose)

  void Validate() const;
};

// What one command runs with: the knobs of both pipelines and one thread count, which
// every stage gets (filter bank, costs, aggregation, label range, graph fit).
struct PipelineOptions {
  ReconstructOptions reconstruct;
  TrackOptions track;
  bool strands = true;  // `hair4d run`: trace and carry strands after the frames (strand_pass.h)
  StrandTrackerOptions strand_tracker;
  bool strands_usd = true;  // the strand pass ends by writing strands/strands.usd (strands_usd.h)
  // `run`, `track`: the template file to track (template_file.h); empty = build one on the first
  // frame. run.json records its path and digest.
  std::string template_file;
  // `run`, `track`: head poses to use instead of the head stage (head_pose_file.h; a take's
  // `hair4d head --template` pass); empty = the head stage, or OUT/head/ without it.
  std::string head_pose_file;
  int num_threads = 2;  // worker threads of every stage; [1, 64]

  // The options as the stages run them: num_threads in every stage's struct.
  ReconstructOptions ReconstructWithThreads() const;
  TrackOptions TrackWithThreads() const;
  void Validate() const;
};

// Which knobs a command has: reconstruct's, track's, both and the strands' (run), the
// strands' (strands) or the head's (head); all have --threads.
enum class PipelineKnobs { kReconstruct, kTrack, kRun, kStrands, kHead };

// The knobs of `knobs`, bound to the fields of *options (flags and run.json keys).
OptionTable MakeOptionTable(PipelineOptions* options, PipelineKnobs knobs);
// The knobs' values as run.json records them.
nlohmann::json OptionsJson(const PipelineOptions& options, PipelineKnobs knobs);
// PipelineOptions::Validate, with an error naming the flag of the field it names.
void ValidateOptions(const PipelineOptions& options, PipelineKnobs knobs);

}  // namespace hair4d
