// Temporal-consistency figures of a tracked mesh sequence against synthetic
// ground truth (ALGORITHM.md §9, issue "Temporal module"). Compute only.
//
// Ground-truth material points: core/eval/strand_distance.h SampleStrands.
//   displacement error after N frames: each vertex is matched to the true sample
//     nearest to it in the first frame; after N frames, |Δvertex − Δsample|;
//   jitter: mean |x_{t+1} − 2x_t + x_{t−1}| over vertex paths (and over the
//     matched true paths, beside it);
//   mesh accuracy: median distance from the vertices to the nearest true strand.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "core/eval/strand_distance.h"
#include "core/geometry/nearest_neighbors.h"

namespace hair4d {

// Mean |second difference| of paths: paths[t][i] is point i at frame t.
// Frames with a different point count are skipped. 0 for fewer than 3 frames.
double MeanJitter(const std::vector<std::vector<Eigen::Vector3f>>& paths);

struct DisplacementScores {
  int vertices = 0;
  double median_error_mm = 0;  // |Δvertex − Δtrue| after the last frame
  double p90_error_mm = 0;
  double median_true_motion_mm = 0;     // |Δtrue| of the matched samples, for scale
  double median_tracked_motion_mm = 0;  // |Δvertex|
  // Share of the true motion the vertices followed: Δvertex·Δtrue / |Δtrue|²
  // (1 = all of it, 0 = stood still), median over samples that moved > 1 mm.
  double median_followed_share = 0;
  double median_match_distance_mm = 0;  // vertex to its sample in the first frame
};

// `first_vertices`/`last_vertices`: the same vertices in the first and last frame;
// `first_truth`/`last_truth`: the true samples in those frames.
DisplacementScores ScoreDisplacement(const std::vector<Eigen::Vector3f>& first_vertices,
                                     const std::vector<Eigen::Vector3f>& last_vertices,
                                     const std::vector<Eigen::Vector3f>& first_truth,
                                     const std::vector<Eigen::Vector3f>& last_truth);

// For each vertex, the index of the nearest true sample (first frame).
std::vector<int> MatchToTruth(const std::vector<Eigen::Vector3f>& vertices,
                              const NearestNeighbors3d& truth_index);

}  // namespace hair4d
