#include "temporal/temporal_metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/util/statistics.h"

namespace hair4d {

double MeanJitter(const std::vector<std::vector<Eigen::Vector3f>>& paths) {
  double sum = 0;
  long count = 0;
  for (size_t t = 1; t + 1 < paths.size(); ++t) {
    const auto &a = paths[t - 1], &b = paths[t], &c = paths[t + 1];
    if (a.size() != b.size() || b.size() != c.size()) continue;
    for (size_t i = 0; i < b.size(); ++i) {
      sum += (c[i] - 2 * b[i] + a[i]).norm();
      ++count;
    }
  }
  return count > 0 ? sum / count : 0.0;
}

std::vector<int> MatchToTruth(const std::vector<Eigen::Vector3f>& vertices,
                              const NearestNeighbors3d& truth_index) {
  std::vector<int> out;
  for (const auto& n : truth_index.Nearest(vertices)) out.push_back(n.index);
  return out;
}

DisplacementScores ScoreDisplacement(const std::vector<Eigen::Vector3f>& first_vertices,
                                     const std::vector<Eigen::Vector3f>& last_vertices,
                                     const std::vector<Eigen::Vector3f>& first_truth,
                                     const std::vector<Eigen::Vector3f>& last_truth) {
  DisplacementScores scores;
  std::vector<double> error, motion, match, tracked, followed;
  for (size_t i = 0; i < first_vertices.size() && i < last_vertices.size(); ++i) {
    const Eigen::Vector3f dv = last_vertices[i] - first_vertices[i];
    const Eigen::Vector3f dt = last_truth[i] - first_truth[i];
    error.push_back((dv - dt).norm() * 1e3);
    motion.push_back(dt.norm() * 1e3);
    match.push_back((first_vertices[i] - first_truth[i]).norm() * 1e3);
    tracked.push_back(dv.norm() * 1e3);
    if (dt.norm() > 1e-3f) followed.push_back(dv.dot(dt) / dt.squaredNorm());
  }
  scores.vertices = static_cast<int>(error.size());
  scores.median_error_mm = Quantile(error, 0.5);
  scores.p90_error_mm = Quantile(error, 0.9);
  scores.median_true_motion_mm = Quantile(motion, 0.5);
  scores.median_match_distance_mm = Quantile(match, 0.5);
  scores.median_tracked_motion_mm = Quantile(tracked, 0.5);
  scores.median_followed_share = followed.empty() ? 0.0 : Quantile(followed, 0.5);
  return scores;
}

}  // namespace hair4d
