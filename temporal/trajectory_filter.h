// Temporal de-noising of vertex trajectories over ±radius frames
// (ALGORITHM.md §8.4). Each vertex position becomes a weighted mean over the
// window, weights w_s = exp(−s²/2σ_t²) · exp(−|r_s|²/2σ_r²), where
// r_s = x_{t+s} − x_t − s·v_t is the deviation from the local constant-velocity
// path, and each neighbour enters as x_{t+s} − s·v_t, so linear motion passes
// unchanged. Inside a segment the window is symmetric and v_t is the central
// difference; near a segment's (or the sequence's) ends it is one-sided and v_t
// is the time-weighted least-squares slope over it (a local linear fit, which
// keeps the first and last frames from being left unfiltered). The range term
// keeps real detail (a deviation much larger than σ_r is not averaged away).
// Frames only mix within one template segment (same topology). Streaming: a
// frame leaves the filter `radius` frames late.
#pragma once

#include <deque>
#include <string>
#include <vector>

#include "temporal/sequence_tracker.h"

namespace hair4d {

struct TrajectoryFilterOptions {
  // Window half-width, frames; [0, 10]; 0 disables the filter; docs/DEFAULTS.md.
  int radius_frames = 4;
  double sigma_time_frames = 2.0;  // σ_t, frames; > 0
  double sigma_range_m = 0.004;    // σ_r, metres; > 0 (above the tracked noise, below real detail)

  // Throws OptionsError naming the field, value and rule.
  void Validate() const;
};

class TrajectoryFilter {
 public:
  explicit TrajectoryFilter(const TrajectoryFilterOptions& options);

  // Adds the next tracked frame; returns the frames that are now complete
  // (filtered), oldest first.
  std::vector<TrackedFrame> Push(TrackedFrame frame);
  // Returns the remaining frames at the end of the sequence.
  std::vector<TrackedFrame> Flush();

  // Frames held back (for resuming a killed run with the same results), as part of the
  // sequence's resume state (pipeline/sequence_pipeline.h).
  void SaveState(internal::StateWriter* writer) const;
  void LoadState(internal::StateReader* reader);

 private:
  TrackedFrame Filtered(size_t index) const;

  TrajectoryFilterOptions options_;
  std::deque<TrackedFrame> window_;  // raw frames, the one to emit next at `pending_`
  size_t pending_ = 0;               // index in window_ of the next frame to emit
};

}  // namespace hair4d
