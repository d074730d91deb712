// Hair strands through time (ALGORITHM.md §11): the strands of the last frame are carried to
// the next one by the tracked template's motion and refined against that frame's oriented
// points; new strands are traced at key-frames where no strand runs.
//
// One step, frame t−1 → t:
//   1. Carry: each strand point moves with the template vertices nearest to it at t−1 (its
//      carry_neighbors nearest, weights (1 − d/d_max)² normalised, d_max the distance to the
//      next one, as the deformation graph weighs its nodes): by Σ w_i (v_i(t) − v_i(t−1)).
//      Without a template (no tracked sequence) the points stay where they were.
//   2. Refine (active strands): the frame's points within refine_radius_m of a strand point
//      whose tangent is within refine_max_angle_deg of the strand's pull it across the strand
//      toward their confidence-weighted centroid, by refine_rate of the way (a running average
//      over frames, so noise is averaged, not followed); then smoothing_iterations Laplacian
//      passes along the strand, and every segment kept within (1 ± max_stretch) of the
//      tracing spacing. A point is supported when refine_min_support points pull it.
//   3. A strand whose share of supported points stays below min_support_share for
//      retire_after_frames frames in a row becomes inactive, for good: it is still carried
//      (step 1) and written, so ids never shift, but no longer refined, and its hair can get
//      a new strand. (Each frame's points cover a different part of the hair, so one frame
//      without support is not enough.) forget_after_frames frames later it leaves the set
//      (its id is never given again), so that the set stays bounded over long sequences.
//   4. Key-frames (the first frame, every keyframe_interval-th frame, and the tracker's own
//      key-frames): strands are traced (core/strands/strand_tracing.h) where no active
//      strand runs, and get new ids.
// A strand keeps its id and its point count for ever. Velocity = (p(t) − p(t−1)) / Δt.
// The step reads only its arguments (float32, as the files store them), so a run resumed
// from the files on disk gives the same strands as one that never stopped. Metres, seconds.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "core/stereo/line_fusion.h"
#include "core/strands/strand_set.h"
#include "core/strands/strand_tracing.h"

namespace hair4d {

struct StrandTrackerOptions {
  StrandTracingOptions tracing;
  int carry_neighbors = 4;           // template vertices that carry a strand point; [1, 16]
  double refine_radius_m = 0.002;    // radius of the points that pull a strand point, m; (0, 0.02]
  double refine_max_angle_deg = 30;  // largest tangent difference of a pulling point; (0, 90)
  int refine_min_support = 3;      // pulling points for a strand point to count as supported; ≥ 1
  double refine_rate = 0.1;        // share of the pull applied in one frame; (0, 1]
  int smoothing_iterations = 2;    // Laplacian passes along a strand after the pull; [0, 100]
  double max_stretch = 0.1;        // segment length bound around the tracing spacing; (0, 1)
  double min_support_share = 0.3;  // supported share below which a frame does not support; [0, 1]
  int retire_after_frames = 5;     // frames in a row without support that retire a strand; ≥ 1
  int forget_after_frames = 20;    // frames a retired strand stays in the set; 0 = for ever; ≥ 0
  int keyframe_interval = 10;      // frames between searches for new strands, 0 = first only; ≥ 0

  // Throws OptionsError naming the field, its value and the rule.
  void Validate() const;
};

struct StrandStepSummary {
  bool key_frame = false;  // new strands were searched for
  int strands = 0;         // all strands, active and inactive
  int active = 0;
  int born = 0;                // new strands (new ids) in this frame
  int retired = 0;             // strands that turned inactive in this frame
  int unsupported = 0;         // active strands without support in this frame
  int forgotten = 0;           // retired strands that left the set in this frame
  double supported_share = 0;  // supported share of the active strands' points
  StrandTracingSummary tracing;
};

// The strands of frame `frame` at `time_s`. `previous`: the strands of the previous frame
// (nullptr for the first frame or a frame after a gap). `template_before`, `template_now`:
// the tracked template's vertices at the previous frame and this one (same order; both
// empty without a tracked sequence). `tracker_key_frame`: the template was re-registered here.
StrandSet StepStrands(const StrandSet* previous, int frame, double time_s,
                      const OrientedPoints& points,
                      const std::vector<Eigen::Vector3f>& template_before,
                      const std::vector<Eigen::Vector3f>& template_now, bool tracker_key_frame,
                      const StrandTrackerOptions& options, StrandStepSummary* summary = nullptr);

}  // namespace hair4d
