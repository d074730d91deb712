#include "temporal/temporal_metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/eval/depth_eval.h"

namespace hair4d {

StrandSamples SampleStrands(const std::vector<Eigen::Vector3d>& points,
                            const std::vector<std::vector<int>>& lines, double spacing_m) {
  StrandSamples out;
  for (size_t l = 0; l < lines.size(); ++l) {
    const auto& line = lines[l];
    for (size_t s = 0; s + 1 < line.size(); ++s) {
      const Eigen::Vector3d a = points[line[s]], b = points[line[s + 1]];
      const int steps = std::max(1, static_cast<int>(std::ceil((b - a).norm() / spacing_m)));
      // The segment's first point belongs to it; the last segment adds its end.
      const int last = s + 2 == line.size() ? steps : steps - 1;
      for (int k = 0; k <= last; ++k) {
        const float f = static_cast<float>(k) / steps;
        out.points.push_back((a + (b - a) * f).cast<float>());
        out.samples.push_back({static_cast<int>(l), static_cast<int>(s), f});
      }
    }
  }
  return out;
}

std::vector<Eigen::Vector3f> LocateSamples(const std::vector<StrandSample>& samples,
                                           const std::vector<Eigen::Vector3d>& points,
                                           const std::vector<std::vector<int>>& lines) {
  std::vector<Eigen::Vector3f> out;
  out.reserve(samples.size());
  for (const StrandSample& s : samples) {
    const auto& line = lines[s.line];
    const Eigen::Vector3d a = points[line[s.segment]], b = points[line[s.segment + 1]];
    out.push_back((a + (b - a) * s.fraction).cast<float>());
  }
  return out;
}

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
  std::vector<double> error, motion, match;
  for (size_t i = 0; i < first_vertices.size() && i < last_vertices.size(); ++i) {
    const Eigen::Vector3f dv = last_vertices[i] - first_vertices[i];
    const Eigen::Vector3f dt = last_truth[i] - first_truth[i];
    error.push_back((dv - dt).norm() * 1e3);
    motion.push_back(dt.norm() * 1e3);
    match.push_back((first_vertices[i] - first_truth[i]).norm() * 1e3);
  }
  scores.vertices = static_cast<int>(error.size());
  scores.median_error_mm = Quantile(error, 0.5);
  scores.p90_error_mm = Quantile(error, 0.9);
  scores.median_true_motion_mm = Quantile(motion, 0.5);
  scores.median_match_distance_mm = Quantile(match, 0.5);
  return scores;
}

}  // namespace hair4d
