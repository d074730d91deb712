// Temporal-consistency figures of a tracked mesh sequence against synthetic
// ground truth (ALGORITHM.md §9, issue "Temporal module"). Compute only.
//
// Ground-truth material points: the true strands resampled along each segment;
// a sample is (strand, segment, fraction), so the same sample is found in every
// frame (strand i, point j is the same material point in every frame).
//   displacement error after N frames: each vertex is matched to the true sample
//     nearest to it in the first frame; after N frames, |Δvertex − Δsample|;
//   jitter: mean |x_{t+1} − 2x_t + x_{t−1}| over vertex paths (and over the
//     matched true paths, beside it);
//   mesh accuracy: median distance from the vertices to the nearest true strand.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "core/geometry/nearest_neighbors.h"

namespace hair4d {

// One resampled true-strand point, as a material point.
struct StrandSample {
  int line = 0;       // polyline (strand) index
  int segment = 0;    // segment index within the polyline
  float fraction = 0; // position along the segment, [0, 1]
};

struct StrandSamples {
  std::vector<Eigen::Vector3f> points;
  std::vector<StrandSample> samples;
};

// Resamples polylines every `spacing_m` or closer, keeping material parameters.
StrandSamples SampleStrands(const std::vector<Eigen::Vector3d>& points,
                            const std::vector<std::vector<int>>& lines, double spacing_m);

// Positions of `samples` in another frame of the same strands (same topology).
std::vector<Eigen::Vector3f> LocateSamples(const std::vector<StrandSample>& samples,
                                           const std::vector<Eigen::Vector3d>& points,
                                           const std::vector<std::vector<int>>& lines);

// Mean |second difference| of paths: paths[t][i] is point i at frame t.
// Frames with a different point count are skipped. 0 for fewer than 3 frames.
double MeanJitter(const std::vector<std::vector<Eigen::Vector3f>>& paths);

struct DisplacementScores {
  int vertices = 0;
  double median_error_mm = 0;        // |Δvertex − Δtrue| after the last frame
  double p90_error_mm = 0;
  double median_true_motion_mm = 0;  // |Δtrue| of the matched samples, for scale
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
