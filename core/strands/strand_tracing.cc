#include "core/strands/strand_tracing.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/strands/point_grid.h"
#include "core/strands/strand_set.h"
#include "core/util/error.h"

namespace hair4d {
namespace {

constexpr double kPi = 3.14159265358979323846;

double Cos(double deg) { return std::cos(deg * kPi / 180.0); }

// The weighted tangent and centroid of the points that support a step at `p` along `d`.
struct LocalFit {
  int count = 0;
  Eigen::Vector3f direction = Eigen::Vector3f::Zero();
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
};

class Tracer {
 public:
  Tracer(const OrientedPoints& points, const StrandTracingOptions& options)
      : points_(points),
        options_(options),
        grid_(options.support_radius_m),
        cover_(options.cover_radius_m),
        cos_max_angle_(static_cast<float>(Cos(options.max_angle_deg))),
        cos_max_turn_(static_cast<float>(Cos(options.max_turn_deg))) {
    for (int i = 0; i < points.size(); ++i) grid_.Insert(i, points.positions[i]);
  }

  void Cover(const std::vector<Eigen::Vector3f>& strand_points,
             const std::vector<Eigen::Vector3f>& directions) {
    for (size_t k = 0; k < strand_points.size(); ++k) {
      cover_.Insert(static_cast<int>(cover_directions_.size()), strand_points[k]);
      cover_directions_.push_back(directions[k]);
    }
  }

  bool Covered(const Eigen::Vector3f& p, const Eigen::Vector3f& d) const {
    bool covered = false;
    cover_.ForEachWithin(p, options_.cover_radius_m, [&](int index, const Eigen::Vector3f&, float) {
      if (std::abs(cover_directions_[index].dot(d)) >= cos_max_angle_) {
        covered = true;
      }
    });
    return covered;
  }

  LocalFit Fit(const Eigen::Vector3f& p, const Eigen::Vector3f& d) const {
    LocalFit fit;
    const float inv_two_sigma2 =
        static_cast<float>(2.0 / (options_.support_radius_m * options_.support_radius_m));
    float sum_w = 0;
    grid_.ForEachWithin(
        p, options_.support_radius_m, [&](int index, const Eigen::Vector3f& q, float d2) {
          const Eigen::Vector3f& e = points_.directions[index];
          const float c = e.dot(d);
          if (std::abs(c) < cos_max_angle_) return;
          const float w = points_.confidence[index] * std::exp(-d2 * inv_two_sigma2);
          if (!(w > 0)) return;
          ++fit.count;
          fit.direction += (c < 0 ? -w : w) * e;
          fit.centroid += w * q;
          sum_w += w;
        });
    if (sum_w > 0 && fit.direction.norm() > 0) {
      fit.direction.normalize();
      fit.centroid /= sum_w;
    } else {
      fit.count = 0;
    }
    return fit;
  }

  // Points from `start` along `d`, not including `start`.
  std::vector<Eigen::Vector3f> TraceOneWay(const Eigen::Vector3f& start,
                                           const Eigen::Vector3f& d0) const {
    std::vector<Eigen::Vector3f> out;
    Eigen::Vector3f p = start, d = d0;
    const float step = static_cast<float>(options_.step_m);
    for (int s = 0; s < options_.max_steps; ++s) {
      const LocalFit fit = Fit(p + step * d, d);
      if (fit.count < options_.min_support) {
        ++stops_[0];
        break;
      }
      const Eigen::Vector3f dir = fit.direction.dot(d) < 0 ? -fit.direction : fit.direction;
      if (dir.dot(d) < cos_max_turn_) {
        ++stops_[1];
        break;
      }
      Eigen::Vector3f next = p + step * dir;
      Eigen::Vector3f across = fit.centroid - next;
      across -= across.dot(dir) * dir;
      next += across;
      const Eigen::Vector3f moved = next - p;
      const float length = moved.norm();
      if (length < 0.3f * step) {
        ++stops_[3];
        break;
      }
      const Eigen::Vector3f heading = moved / length;
      if (heading.dot(d) < cos_max_turn_) {
        ++stops_[1];
        break;
      }
      if (Covered(next, heading)) {
        ++stops_[2];
        break;
      }
      out.push_back(next);
      p = next;
      d = heading;
    }
    return out;
  }

 private:
  const OrientedPoints& points_;
  const StrandTracingOptions& options_;
  PointGrid grid_;
  PointGrid cover_;
  std::vector<Eigen::Vector3f> cover_directions_;
  float cos_max_angle_, cos_max_turn_;

 public:
  mutable int stops_[5] = {0, 0, 0, 0, 0};  // support, turn, covered, stalled, steps
};

// Unit tangent leaving the polyline at its first point (front = true) or last point, pointing
// out of the strand; from the point `reach` samples in.
Eigen::Vector3f EndTangent(const std::vector<Eigen::Vector3f>& s, bool front) {
  const size_t reach = std::min<size_t>(3, s.size() - 1);
  const Eigen::Vector3f d = front ? s[0] - s[reach] : s.back() - s[s.size() - 1 - reach];
  const float n = d.norm();
  return n > 0 ? Eigen::Vector3f(d / n) : Eigen::Vector3f::Zero();
}

}  // namespace

void StrandTracingOptions::Validate() const {
  const char* kName = "StrandTracingOptions";
  RequireOption(step_m > 0 && step_m <= 0.01, kName, "step_m", step_m, "must be in (0, 0.01]");
  RequireOption(support_radius_m > 0 && support_radius_m <= 0.02, kName, "support_radius_m",
                support_radius_m, "must be in (0, 0.02]");
  RequireOption(max_angle_deg > 0 && max_angle_deg < 90, kName, "max_angle_deg", max_angle_deg,
                "must be in (0, 90)");
  RequireOption(min_support >= 1 && min_support <= 1000, kName, "min_support", min_support,
                "must be in [1, 1000]");
  RequireOption(max_turn_deg > 0 && max_turn_deg <= 90, kName, "max_turn_deg", max_turn_deg,
                "must be in (0, 90]");
  RequireOption(min_seed_confidence >= 0 && min_seed_confidence <= 1, kName, "min_seed_confidence",
                min_seed_confidence, "must be in [0, 1]");
  RequireOption(cover_radius_m > 0 && cover_radius_m <= 0.02, kName, "cover_radius_m",
                cover_radius_m, "must be in (0, 0.02]");
  RequireOption(min_length_m >= 0 && min_length_m <= 1, kName, "min_length_m", min_length_m,
                "must be in [0, 1]");
  RequireOption(max_steps >= 1 && max_steps <= 100000, kName, "max_steps", max_steps,
                "must be in [1, 100000]");
  RequireOption(link_max_gap_m >= 0 && link_max_gap_m <= 0.05, kName, "link_max_gap_m",
                link_max_gap_m, "must be in [0, 0.05]");
  RequireOption(link_max_angle_deg > 0 && link_max_angle_deg <= 90, kName, "link_max_angle_deg",
                link_max_angle_deg, "must be in (0, 90]");
  RequireOption(smoothing_iterations >= 0 && smoothing_iterations <= 100, kName,
                "smoothing_iterations", smoothing_iterations, "must be in [0, 100]");
  RequireOption(resample_m > 0 && resample_m <= 0.01, kName, "resample_m", resample_m,
                "must be in (0, 0.01]");
}

std::vector<Eigen::Vector3f> SmoothPolyline(std::vector<Eigen::Vector3f> points, int iterations) {
  for (int it = 0; it < iterations && points.size() > 2; ++it) {
    std::vector<Eigen::Vector3f> next = points;
    for (size_t k = 1; k + 1 < points.size(); ++k) {
      next[k] = 0.5f * points[k] + 0.25f * (points[k - 1] + points[k + 1]);
    }
    points.swap(next);
  }
  return points;
}

std::vector<Eigen::Vector3f> ResamplePolyline(const std::vector<Eigen::Vector3f>& points,
                                              double spacing_m) {
  if (points.size() < 2) return points;
  const double total = PolylineLength(points);
  const int segments = std::max(1, static_cast<int>(std::round(total / spacing_m)));
  const double spacing = total / segments;
  std::vector<Eigen::Vector3f> out = {points.front()};
  size_t k = 1;
  double walked = 0;  // arc length at points[k - 1]
  for (int i = 1; i < segments; ++i) {
    const double target = i * spacing;
    while (k + 1 < points.size() && walked + (points[k] - points[k - 1]).norm() < target) {
      walked += (points[k] - points[k - 1]).norm();
      ++k;
    }
    const double seg = (points[k] - points[k - 1]).norm();
    const float t = seg > 0 ? static_cast<float>(std::clamp((target - walked) / seg, 0.0, 1.0)) : 0;
    out.push_back(points[k - 1] + t * (points[k] - points[k - 1]));
  }
  out.push_back(points.back());
  return out;
}

std::vector<std::vector<Eigen::Vector3f>> LinkStrands(
    std::vector<std::vector<Eigen::Vector3f>> strands, const StrandTracingOptions& options,
    int* links) {
  if (links != nullptr) *links = 0;
  const int n = static_cast<int>(strands.size());
  if (n < 2 || options.link_max_gap_m <= 0) return strands;
  // End e = 2·s + (0 front, 1 back).
  std::vector<Eigen::Vector3f> end_point(2 * n), end_out(2 * n);
  PointGrid grid(options.link_max_gap_m);
  for (int s = 0; s < n; ++s) {
    end_point[2 * s] = strands[s].front();
    end_point[2 * s + 1] = strands[s].back();
    end_out[2 * s] = EndTangent(strands[s], true);
    end_out[2 * s + 1] = EndTangent(strands[s], false);
    grid.Insert(2 * s, end_point[2 * s]);
    grid.Insert(2 * s + 1, end_point[2 * s + 1]);
  }
  const float cos_max = static_cast<float>(Cos(options.link_max_angle_deg));
  struct Candidate {
    double cost;
    int a, b;
  };
  std::vector<Candidate> candidates;
  for (int a = 0; a < 2 * n; ++a) {
    grid.ForEachWithin(
        end_point[a], options.link_max_gap_m, [&](int b, const Eigen::Vector3f& q, float d2) {
          if (b <= a || b / 2 == a / 2) return;
          // Ends must face each other: a leaves along end_out[a], b along
          // end_out[b], so a's tangent continues into −end_out[b].
          const float cos_ends = -end_out[a].dot(end_out[b]);
          if (cos_ends < cos_max) return;
          float cos_gap = 1;
          const Eigen::Vector3f gap = q - end_point[a];
          const float g = gap.norm();
          if (g > 0.2f * options.step_m) {
            cos_gap = std::min(end_out[a].dot(gap / g), -end_out[b].dot(gap / g));
          }
          if (cos_gap < cos_max) return;
          const double angle =
              std::acos(std::clamp(std::min(cos_ends, cos_gap), -1.0f, 1.0f)) * 180.0 / kPi;
          candidates.push_back(
              {std::sqrt(d2) / options.link_max_gap_m + angle / options.link_max_angle_deg, a, b});
        });
  }
  std::sort(candidates.begin(), candidates.end(), [](const Candidate& x, const Candidate& y) {
    return x.cost != y.cost ? x.cost < y.cost : (x.a != y.a ? x.a < y.a : x.b < y.b);
  });
  // Union-find over strands for loops; partner of each end.
  std::vector<int> root(n), partner(2 * n, -1);
  std::iota(root.begin(), root.end(), 0);
  const auto find = [&](int s) {
    while (root[s] != s) s = root[s] = root[root[s]];
    return s;
  };
  for (const Candidate& c : candidates) {
    if (partner[c.a] >= 0 || partner[c.b] >= 0) continue;
    const int ra = find(c.a / 2), rb = find(c.b / 2);
    if (ra == rb) continue;
    root[ra] = rb;
    partner[c.a] = c.b;
    partner[c.b] = c.a;
    if (links != nullptr) ++*links;
  }
  // Walk each chain from a free end.
  std::vector<std::vector<Eigen::Vector3f>> out;
  std::vector<bool> used(n, false);
  for (int s = 0; s < n; ++s) {
    if (used[s]) continue;
    // Find a chain end: walk from s's front until an end has no partner.
    int end = 2 * s;  // leaving s through its front
    int guard = 0;
    while (partner[end] >= 0 && guard++ <= n) {
      const int other = partner[end];
      end = (other / 2) * 2 + (1 - other % 2);  // the far end of the linked strand
    }
    // `end` is a free end; build the chain starting there.
    std::vector<Eigen::Vector3f> chain;
    int e = end;
    while (true) {
      const int t = e / 2;
      used[t] = true;
      std::vector<Eigen::Vector3f> piece = strands[t];
      if (e % 2 == 1) std::reverse(piece.begin(), piece.end());  // enter at e, leave at the other
      chain.insert(chain.end(), piece.begin(), piece.end());
      const int leave = 2 * t + (1 - e % 2);
      if (partner[leave] < 0) break;
      e = partner[leave];
    }
    out.push_back(std::move(chain));
  }
  return out;
}

std::vector<std::vector<Eigen::Vector3f>> TraceStrands(
    const OrientedPoints& points, const StrandTracingOptions& options,
    StrandTracingSummary* summary, const std::vector<Eigen::Vector3f>& covered,
    const std::vector<Eigen::Vector3f>& covered_directions) {
  options.Validate();
  StrandTracingSummary local;
  StrandTracingSummary& sum = summary != nullptr ? *summary : local;
  sum = {};
  Tracer tracer(points, options);
  if (!covered.empty()) tracer.Cover(covered, covered_directions);

  std::vector<int> seeds;
  for (int i = 0; i < points.size(); ++i) {
    if (points.confidence[i] >= options.min_seed_confidence) seeds.push_back(i);
  }
  std::stable_sort(seeds.begin(), seeds.end(),
                   [&](int a, int b) { return points.confidence[a] > points.confidence[b]; });

  std::vector<std::vector<Eigen::Vector3f>> traced;
  for (const int seed : seeds) {
    const Eigen::Vector3f& d = points.directions[seed];
    if (tracer.Covered(points.positions[seed], d)) continue;
    const LocalFit fit = tracer.Fit(points.positions[seed], d);
    if (fit.count < options.min_support) continue;
    const Eigen::Vector3f dir = fit.direction.dot(d) < 0 ? -fit.direction : fit.direction;
    Eigen::Vector3f start = points.positions[seed];
    Eigen::Vector3f across = fit.centroid - start;
    start += across - across.dot(dir) * dir;
    ++sum.seeds;
    std::vector<Eigen::Vector3f> back = tracer.TraceOneWay(start, -dir);
    const std::vector<Eigen::Vector3f> forward = tracer.TraceOneWay(start, dir);
    std::reverse(back.begin(), back.end());
    back.push_back(start);
    back.insert(back.end(), forward.begin(), forward.end());
    if (back.size() < 2 || PolylineLength(back) < options.min_length_m) {
      ++sum.dropped_short;
      continue;
    }
    ++sum.traced;
    tracer.Cover(back, PolylineTangents(back));
    traced.push_back(std::move(back));
  }

  std::vector<std::vector<Eigen::Vector3f>> linked =
      LinkStrands(std::move(traced), options, &sum.links);
  std::vector<std::vector<Eigen::Vector3f>> out;
  out.reserve(linked.size());
  for (auto& strand : linked) {
    std::vector<Eigen::Vector3f> resampled = ResamplePolyline(
        SmoothPolyline(std::move(strand), options.smoothing_iterations), options.resample_m);
    if (resampled.size() >= 2) out.push_back(std::move(resampled));
  }
  sum.strands = static_cast<int>(out.size());
  sum.stops_support = tracer.stops_[0];
  sum.stops_turn = tracer.stops_[1];
  sum.stops_covered = tracer.stops_[2];
  sum.stops_stalled = tracer.stops_[3];
  return out;
}

}  // namespace hair4d
