#include "core/eval/strand_distance.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hair4d {
namespace {

constexpr int kCandidates = 8;

double SegmentDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                       const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

}  // namespace

StrandSamples SampleStrands(const std::vector<Eigen::Vector3d>& points,
                            const std::vector<std::vector<int>>& lines, double spacing_m) {
  StrandSamples out;
  for (size_t l = 0; l < lines.size(); ++l) {
    const auto& line = lines[l];
    for (size_t s = 0; s + 1 < line.size(); ++s) {
      const Eigen::Vector3d a = points[line[s]], b = points[line[s + 1]];
      const int steps = std::max(1, static_cast<int>(std::ceil((b - a).norm() / spacing_m)));
      // A segment owns its first point; the last segment adds its end point.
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

StrandDistance::StrandDistance(const std::vector<Eigen::Vector3d>& points,
                               const std::vector<std::vector<int>>& lines, double spacing_m)
    : points_(points),
      lines_(lines),
      samples_(SampleStrands(points, lines, spacing_m)),
      index_(samples_.points) {}

std::vector<double> StrandDistance::Distance(const std::vector<Eigen::Vector3f>& queries) const {
  std::vector<double> out;
  out.reserve(queries.size());
  for (const StrandHit& hit : Nearest(queries)) out.push_back(hit.distance_m);
  return out;
}

std::vector<StrandHit> StrandDistance::Nearest(const std::vector<Eigen::Vector3f>& queries) const {
  std::vector<StrandHit> out(queries.size(),
                             {std::numeric_limits<double>::infinity(), Eigen::Vector3f::Zero()});
  if (samples_.points.empty() || queries.empty()) return out;
  const int k = std::min<int>(kCandidates, static_cast<int>(samples_.points.size()));
  const auto nearest = index_.KNearest(queries, k);
  for (size_t q = 0; q < queries.size(); ++q) {
    const Eigen::Vector3d p = queries[q].cast<double>();
    StrandHit& best = out[q];
    for (int i = 0; i < k; ++i) {
      const int index = nearest[q * k + i].index;
      if (index < 0) continue;
      const StrandSample& s = samples_.samples[index];
      const auto& line = lines_[s.line];
      const int first = std::max(0, s.segment - 1);
      const int last = std::min(static_cast<int>(line.size()) - 2, s.segment + 1);
      for (int seg = first; seg <= last; ++seg) {
        const Eigen::Vector3d& a = points_[line[seg]];
        const Eigen::Vector3d& b = points_[line[seg + 1]];
        const double d = SegmentDistance(p, a, b);
        // A zero-length segment has no tangent: it loses ties to its neighbours.
        if (d < best.distance_m || (d == best.distance_m && best.tangent.isZero())) {
          best.distance_m = d;
          best.tangent = (b - a).normalized().cast<float>();
        }
      }
    }
  }
  return out;
}

}  // namespace hair4d
