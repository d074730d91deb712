// Hair strands of one frame from its oriented points (position, unit 3D tangent with no
// sign, confidence; core/stereo/line_fusion.h), the first step of ALGORITHM.md §11:
//
//   1. Seeds: points of confidence ≥ min_seed_confidence, most confident first, skipping
//      those that an accepted strand already covers.
//   2. Tracing, both ways from a seed: at the current end p with direction d, the points
//      within support_radius_m of p + step_m·d whose tangent is within max_angle_deg of d
//      support the step (weights: confidence × a Gaussian of the distance, σ = radius/2).
//      Their weighted tangent is the new direction and the end moves one step along it,
//      then across it onto their weighted centroid ("projected back onto the local
//      points"). Tracing stops where fewer than min_support points support the step, where
//      the direction turns more than max_turn_deg in one step, or where the end comes within
//      cover_radius_m of an accepted strand running the same way (it would run along it).
//   3. Strands shorter than min_length_m are dropped; the rest cover their neighbourhood.
//   4. Linking: two strand ends are joined where the gap is ≤ link_max_gap_m and both end
//      tangents and the gap continue each other within link_max_angle_deg; cheapest joins
//      first (gap / max gap + angle / max angle), each end once, no loops.
//   5. Each strand is smoothed along itself and resampled every resample_m.
//
// The result does not depend on thread counts (the tracer is sequential). Metres, degrees
// in options; compute only.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "core/stereo/line_fusion.h"

namespace hair4d {

struct StrandTracingOptions {
  double step_m = 0.001;             // tracing step, metres; (0, 0.01]
  double support_radius_m = 0.002;   // radius of the points that support a step, m; (0, 0.02]
  double max_angle_deg = 30.0;       // largest tangent difference of a supporting point; (0, 90)
  int min_support = 4;               // fewest supporting points to go on; [1, 1000]
  double max_turn_deg = 30.0;        // largest turn in one step, degrees; (0, 90]
  double min_seed_confidence = 0.1;  // weakest point that starts a strand; [0, 1]
  double cover_radius_m = 0.0015;    // spacing of strands: ends closer stop; (0, 0.02]
  double min_length_m = 0.005;       // shorter traced segments are dropped, m; [0, 1]
  int max_steps = 400;               // steps per direction from a seed; [1, 100000]
  double link_max_gap_m = 0.008;     // largest gap that linking bridges, m; [0, 0.05]
  double link_max_angle_deg = 45.0;  // largest bend across a link, degrees; (0, 90]
  int smoothing_iterations = 30;     // Laplacian passes along each strand; [0, 100]
  double resample_m = 0.001;         // spacing of the output points, m; (0, 0.01]

  // Throws OptionsError naming the field, its value and the rule.
  void Validate() const;
};

struct StrandTracingSummary {
  int seeds = 0;          // seeds traced (not already covered)
  int traced = 0;         // traced segments kept (≥ min_length_m)
  int dropped_short = 0;  // traced segments dropped as too short
  int links = 0;          // ends joined
  int strands = 0;        // strands in the result
  // Why the traced ends stopped (two ends per seed; the rest reached max_steps).
  int stops_support = 0, stops_turn = 0, stops_covered = 0, stops_stalled = 0;
};

// Strands as polylines (points resample_m apart, ≥ 2 each), in a deterministic order.
// `covered` (optional): points of strands that already exist (e.g. carried from the last
// frame, with their unit tangents in `covered_directions`); seeds and ends near them are
// treated as covered, so only hair they miss gets new strands.
std::vector<std::vector<Eigen::Vector3f>> TraceStrands(
    const OrientedPoints& points, const StrandTracingOptions& options,
    StrandTracingSummary* summary = nullptr, const std::vector<Eigen::Vector3f>& covered = {},
    const std::vector<Eigen::Vector3f>& covered_directions = {});

// Joins polylines end to end (step 4 above); exposed for tests.
std::vector<std::vector<Eigen::Vector3f>> LinkStrands(
    std::vector<std::vector<Eigen::Vector3f>> strands, const StrandTracingOptions& options,
    int* links = nullptr);

// `iterations` passes of p_k ← p_k/2 + (p_{k−1} + p_{k+1})/4 over the inner points (the ends
// stay).
std::vector<Eigen::Vector3f> SmoothPolyline(std::vector<Eigen::Vector3f> points, int iterations);

// Points every `spacing_m` along the polyline from its first point to its last (which is
// kept); a polyline shorter than spacing_m gives its two ends.
std::vector<Eigen::Vector3f> ResamplePolyline(const std::vector<Eigen::Vector3f>& points,
                                              double spacing_m);

}  // namespace hair4d
