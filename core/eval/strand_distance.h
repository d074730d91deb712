// Distances from points to ground-truth strands (polylines), for evaluation.
//
// The strands are resampled every `spacing_m` (≤ 0.5 mm by default) into
// material samples (strand, segment, fraction), indexed by a kd-tree. A query
// takes its k nearest samples and returns the exact distance to their
// segments and the segments beside them, so the result is the distance to the
// polyline itself, not to the nearest sample (exact unless none of the k
// nearest samples lies on the nearest segment; then it is off by at most
// spacing_m / 2). Nearest() also returns that segment's unit tangent, the true
// strand direction for the 3D direction error (ALGORITHM.md §9). Metres; compute only.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "core/geometry/nearest_neighbors.h"

namespace hair4d {

// One resampled strand point as a material point: the same sample is found in
// every frame of the same strands (strand i, point j is the same material point).
struct StrandSample {
  int line = 0;        // polyline (strand) index
  int segment = 0;     // segment index within the polyline
  float fraction = 0;  // position along the segment, [0, 1]
};

struct StrandSamples {
  std::vector<Eigen::Vector3f> points;
  std::vector<StrandSample> samples;
};

// Resamples polylines every `spacing_m` or closer, keeping material parameters.
StrandSamples SampleStrands(const std::vector<Eigen::Vector3d>& points,
                            const std::vector<std::vector<int>>& lines, double spacing_m);

// Positions of `samples` in another frame of the same strands.
std::vector<Eigen::Vector3f> LocateSamples(const std::vector<StrandSample>& samples,
                                           const std::vector<Eigen::Vector3d>& points,
                                           const std::vector<std::vector<int>>& lines);

// The nearest point of the strands to a query.
struct StrandHit {
  double distance_m = 0;    // +inf without strands
  Eigen::Vector3f tangent;  // unit tangent of the nearest segment; zero without strands
};

class StrandDistance {
 public:
  StrandDistance(const std::vector<Eigen::Vector3d>& points,
                 const std::vector<std::vector<int>>& lines, double spacing_m = 0.5e-3);

  // Distance (metres) from each query to the nearest strand; +inf without strands.
  std::vector<double> Distance(const std::vector<Eigen::Vector3f>& queries) const;
  // Distance and tangent of the nearest segment for each query (the same search).
  std::vector<StrandHit> Nearest(const std::vector<Eigen::Vector3f>& queries) const;

  const StrandSamples& samples() const { return samples_; }
  const NearestNeighbors3d& index() const { return index_; }
  // The strands as given: LocateSamples of samples() in them gives the samples again.
  const std::vector<Eigen::Vector3d>& points() const { return points_; }
  const std::vector<std::vector<int>>& lines() const { return lines_; }

 private:
  std::vector<Eigen::Vector3d> points_;
  std::vector<std::vector<int>> lines_;
  StrandSamples samples_;
  NearestNeighbors3d index_;
};

}  // namespace hair4d
