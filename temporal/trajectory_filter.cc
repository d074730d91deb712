#include "temporal/trajectory_filter.h"

#include <cmath>
#include <vector>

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
  const long at = static_cast<long>(index);
  int left = 0, right = 0;
  while (left < r && same_segment(at - left - 1)) ++left;
  while (right < r && same_segment(at + right + 1)) ++right;
  if (left + right == 0) return out;
  const double inv_2st2 = 1.0 / (2 * options_.sigma_time_frames * options_.sigma_time_frames);
  const double inv_2sr2 = 1.0 / (2 * options_.sigma_range_m * options_.sigma_range_m);
  // Time weights and the weighted-least-squares slope over the window, for the
  // ends of a segment, where the window is one-sided.
  std::vector<double> time_weight(static_cast<size_t>(left + right + 1));
  double w_sum = 0, ws_sum = 0, wss_sum = 0;
  for (int s = -left; s <= right; ++s) {
    const double w = std::exp(-s * s * inv_2st2);
    time_weight[static_cast<size_t>(s + left)] = w;
    w_sum += w;
    ws_sum += w * s;
    wss_sum += w * s * s;
  }
  const double s_mean = ws_sum / w_sum;
  const double s_var = wss_sum / w_sum - s_mean * s_mean;
  const bool symmetric = left == right;
  for (size_t v = 0; v < centre.vertices.size(); ++v) {
    const Eigen::Vector3d x = centre.vertices[v];
    Eigen::Vector3d velocity;
    if (symmetric) {
      velocity = 0.5 * (window_[index + 1].vertices[v] - window_[index - 1].vertices[v]);
    } else {
      Eigen::Vector3d y_mean = Eigen::Vector3d::Zero(), sy = Eigen::Vector3d::Zero();
      for (int s = -left; s <= right; ++s) {
        const double w = time_weight[static_cast<size_t>(s + left)];
        const Eigen::Vector3d& y = window_[index + s].vertices[v];
        y_mean += w * y;
        sy += w * s * y;
      }
      y_mean /= w_sum;
      velocity = (sy / w_sum - s_mean * y_mean) / s_var;
    }
    Eigen::Vector3d sum = x;
    double weight_sum = 1.0;
    for (int s = -left; s <= right; ++s) {
      if (s == 0) continue;
      const Eigen::Vector3d& y = window_[index + s].vertices[v];
      const double deviation2 = (y - x - s * velocity).squaredNorm();
      const double w =
          time_weight[static_cast<size_t>(s + left)] * std::exp(-deviation2 * inv_2sr2);
      // Compare against the constant-velocity path: add y − s·v, so that linear
      // motion passes unchanged whatever the weights.
      sum += w * (y - s * velocity);
      weight_sum += w;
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
