// Exact k-nearest-neighbour queries on 3D points (a kd-tree from FLANN, which
// stays inside nearest_neighbors.cc). Used for evaluation against ground-truth
// strands and for correspondences in template tracking. Distances in metres.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

namespace hair4d {

class NearestNeighbors3d {
 public:
  // Builds the tree over `points` (copied). An empty set is allowed; queries
  // then return no neighbours.
  explicit NearestNeighbors3d(std::vector<Eigen::Vector3f> points);
  ~NearestNeighbors3d();
  NearestNeighbors3d(NearestNeighbors3d&&) noexcept;
  NearestNeighbors3d& operator=(NearestNeighbors3d&&) noexcept;

  size_t size() const;

  struct Neighbor {
    int index = -1;
    float distance_m = 0.0f;
  };
  // Nearest point to each query (index -1 if the set is empty). Threads over queries.
  std::vector<Neighbor> Nearest(const std::vector<Eigen::Vector3f>& queries) const;
  // The k nearest points to each query, row-major: result[q * k + i], nearest first.
  std::vector<Neighbor> KNearest(const std::vector<Eigen::Vector3f>& queries, int k) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hair4d
