#include "core/geometry/nearest_neighbors.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <flann/flann.hpp>
#include <limits>

#include "core/util/parallel_for.h"

namespace hair4d {

struct NearestNeighbors3d::Impl {
  std::vector<Eigen::Vector3f> points;
  std::unique_ptr<flann::Index<flann::L2_Simple<float>>> index;
};

NearestNeighbors3d::NearestNeighbors3d(std::vector<Eigen::Vector3f> points)
    : impl_(std::make_unique<Impl>()) {
  impl_->points = std::move(points);
  if (impl_->points.empty()) return;
  flann::Matrix<float> data(impl_->points.front().data(), impl_->points.size(), 3,
                            sizeof(Eigen::Vector3f));
  impl_->index = std::make_unique<flann::Index<flann::L2_Simple<float>>>(
      data, flann::KDTreeSingleIndexParams(12));
  impl_->index->buildIndex();
}

NearestNeighbors3d::~NearestNeighbors3d() = default;
NearestNeighbors3d::NearestNeighbors3d(NearestNeighbors3d&&) noexcept = default;
NearestNeighbors3d& NearestNeighbors3d::operator=(NearestNeighbors3d&&) noexcept = default;

size_t NearestNeighbors3d::size() const { return impl_->points.size(); }

std::vector<NearestNeighbors3d::Neighbor> NearestNeighbors3d::KNearest(
    const std::vector<Eigen::Vector3f>& queries, int k) const {
  assert(k >= 1);
  std::vector<Neighbor> result(queries.size() * k);
  if (!impl_->index || queries.empty()) return result;
  const int kk = std::min<int>(k, static_cast<int>(impl_->points.size()));
  assert(queries.size() <= static_cast<size_t>(std::numeric_limits<int>::max()));
  // Each query is answered on its own, so the result does not depend on the split.
  auto work = [&](const WorkerShare& share) {
    std::vector<int> indices(kk);
    std::vector<float> dists(kk);
    flann::Matrix<int> idx(indices.data(), 1, kk);
    flann::Matrix<float> dst(dists.data(), 1, kk);
    flann::SearchParams params(flann::FLANN_CHECKS_UNLIMITED);
    for (const int q : share) {
      flann::Matrix<float> query(const_cast<float*>(queries[q].data()), 1, 3);
      impl_->index->knnSearch(query, idx, dst, kk, params);
      for (int i = 0; i < kk; ++i) {
        result[static_cast<size_t>(q) * k + i] = {indices[i], std::sqrt(dists[i])};
      }
    }
  };
  ParallelFor(0, static_cast<int>(queries.size()), std::min(HardwareThreads(), 8), Split::kBlocks,
              work);
  return result;
}

std::vector<NearestNeighbors3d::Neighbor> NearestNeighbors3d::Nearest(
    const std::vector<Eigen::Vector3f>& queries) const {
  return KNearest(queries, 1);
}

}  // namespace hair4d
