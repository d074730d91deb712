#include "temporal/trajectory_filter.h"

#include <cmath>

#include "core/util/error.h"
#include "temporal/state_codec.h"

namespace hair4d {

void TrajectoryFilterOptions::Validate() const {
  if (radius_frames < 0 || radius_frames > 10) {
    throw OptionsError("TrajectoryFilterOptions.radius_frames",
                       std::to_string(radius_frames) + " must be in [0, 10]");
  }
  if (!(sigma_time_frames > 0)) {
    throw OptionsError("TrajectoryFilterOptions.sigma_time_frames",
                       std::to_string(sigma_time_frames) + " must be > 0");
  }
  if (!(sigma_range_m > 0)) {
    throw OptionsError("TrajectoryFilterOptions.sigma_range_m",
                       std::to_string(sigma_range_m) + " must be > 0");
  }
}

TrajectoryFilter::TrajectoryFilter(const TrajectoryFilterOptions& options) : options_(options) {
  options_.Validate();
}

TrackedFrame TrajectoryFilter::Filtered(size_t index) const {
  const TrackedFrame& centre = window_[index];
  TrackedFrame out = centre;
  const int r = options_.radius_frames;
  if (r == 0 || centre.vertices.empty()) return out;
  auto same_segment = [&](long i) {
    return i >= 0 && i < static_cast<long>(window_.size()) &&
           window_[i].segment == centre.segment &&
           window_[i].vertices.size() == centre.vertices.size();
  };
  // Use the largest symmetric window inside the segment, so the filter stays
  // unbiased for linear motion near segment ends too.
  int radius = 0;
  while (radius < r && same_segment(static_cast<long>(index) - radius - 1) &&
         same_segment(static_cast<long>(index) + radius + 1)) {
    ++radius;
  }
  if (radius == 0) return out;
  const TrackedFrame& before = window_[index - 1];
  const TrackedFrame& after = window_[index + 1];
  const double inv_2st2 = 1.0 / (2 * options_.sigma_time_frames * options_.sigma_time_frames);
  const double inv_2sr2 = 1.0 / (2 * options_.sigma_range_m * options_.sigma_range_m);
  for (size_t v = 0; v < centre.vertices.size(); ++v) {
    const Eigen::Vector3d x = centre.vertices[v];
    const Eigen::Vector3d velocity = 0.5 * (after.vertices[v] - before.vertices[v]);
    Eigen::Vector3d sum = x;
    double weight_sum = 1.0;
    for (int s = 1; s <= radius; ++s) {
      for (int sign : {-1, 1}) {
        const Eigen::Vector3d& y = window_[index + sign * s].vertices[v];
        const double deviation2 = (y - x - (sign * s) * velocity).squaredNorm();
        const double w = std::exp(-s * s * inv_2st2 - deviation2 * inv_2sr2);
        // Compare against the constant-velocity path: add y − s·v so that a
        // symmetric pair sums to 2x for linear motion.
        sum += w * (y - (sign * s) * velocity);
        weight_sum += w;
      }
    }
    out.vertices[v] = sum / weight_sum;
  }
  return out;
}

std::vector<TrackedFrame> TrajectoryFilter::Push(TrackedFrame frame) {
  window_.push_back(std::move(frame));
  std::vector<TrackedFrame> ready;
  const size_t r = static_cast<size_t>(options_.radius_frames);
  while (pending_ < window_.size() && window_.size() - pending_ > r) {
    ready.push_back(Filtered(pending_));
    ++pending_;
  }
  while (pending_ > r) {  // keep r frames of history
    window_.pop_front();
    --pending_;
  }
  return ready;
}

std::vector<TrackedFrame> TrajectoryFilter::Flush() {
  std::vector<TrackedFrame> ready;
  while (pending_ < window_.size()) {
    ready.push_back(Filtered(pending_));
    ++pending_;
  }
  window_.clear();
  pending_ = 0;
  return ready;
}

void TrajectoryFilter::SaveState(internal::StateWriter* w) const {
  w->Put<uint64_t>(pending_);
  w->Put<uint64_t>(window_.size());
  for (const TrackedFrame& f : window_) internal::PutTrackedFrame(f, w);
}

void TrajectoryFilter::LoadState(internal::StateReader* r) {
  pending_ = r->Get<uint64_t>();
  const uint64_t n = r->Get<uint64_t>();
  if (pending_ > n || n > 64) throw FormatError(r->source(), "trajectory filter state is corrupt");
  window_.clear();
  for (uint64_t i = 0; i < n; ++i) window_.push_back(internal::GetTrackedFrame(r));
}

}  // namespace hair4d
