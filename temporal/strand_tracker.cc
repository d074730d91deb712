#include "temporal/strand_tracker.h"

#include <algorithm>
#include <cmath>

#include "core/geometry/nearest_neighbors.h"
#include "core/strands/point_grid.h"
#include "core/util/error.h"

namespace hair4d {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Displacement of each of `queries` by the template's motion (step 1).
std::vector<Eigen::Vector3f> CarryDisplacements(const std::vector<Eigen::Vector3f>& queries,
                                                const std::vector<Eigen::Vector3f>& before,
                                                const std::vector<Eigen::Vector3f>& now,
                                                int neighbors) {
  std::vector<Eigen::Vector3f> out(queries.size(), Eigen::Vector3f::Zero());
  if (before.empty() || queries.empty()) return out;
  const NearestNeighbors3d index(before);
  const int k = std::min<int>(neighbors + 1, static_cast<int>(before.size()));
  const auto hits = index.KNearest(queries, k);
  for (size_t q = 0; q < queries.size(); ++q) {
    const auto* h = &hits[q * k];
    const int used = std::max(1, k - 1);
    const float d_max = k > 1 ? h[k - 1].distance_m : 0.0f;
    Eigen::Vector3f sum = Eigen::Vector3f::Zero();
    float sum_w = 0;
    for (int i = 0; i < used; ++i) {
      const float w =
          d_max > 0 ? std::pow(std::max(0.0f, 1.0f - h[i].distance_m / d_max), 2.0f) : 1.0f;
      sum += w * (now[h[i].index] - before[h[i].index]);
      sum_w += w;
    }
    out[q] = sum_w > 0 ? Eigen::Vector3f(sum / sum_w)
                       : Eigen::Vector3f(now[h[0].index] - before[h[0].index]);
  }
  return out;
}

// Step 2 for one strand; returns the number of supported points and sets `confidence`.
int Refine(Strand* strand, const OrientedPoints& points, const PointGrid& grid,
           const StrandTrackerOptions& o) {
  const size_t n = strand->points.size();
  const std::vector<Eigen::Vector3f> tangents = PolylineTangents(strand->points);
  const float cos_max = static_cast<float>(std::cos(o.refine_max_angle_deg * kPi / 180.0));
  const float inv_two_sigma2 = static_cast<float>(2.0 / (o.refine_radius_m * o.refine_radius_m));
  int supported = 0;
  std::vector<Eigen::Vector3f> moved = strand->points;
  for (size_t k = 0; k < n; ++k) {
    const Eigen::Vector3f& p = strand->points[k];
    const Eigen::Vector3f& t = tangents[k];
    int count = 0;
    float sum_w = 0, sum_c = 0;
    Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
    grid.ForEachWithin(p, o.refine_radius_m, [&](int i, const Eigen::Vector3f& q, float d2) {
      if (std::abs(points.directions[i].dot(t)) < cos_max) return;
      const float w = points.confidence[i] * std::exp(-d2 * inv_two_sigma2);
      if (!(w > 0)) return;
      ++count;
      sum_w += w;
      sum_c += points.confidence[i];
      centroid += w * q;
    });
    if (count >= o.refine_min_support) {
      ++supported;
      Eigen::Vector3f across = centroid / sum_w - p;
      across -= across.dot(t) * t;
      moved[k] = p + static_cast<float>(o.refine_rate) * across;
      strand->confidence[k] = sum_c / static_cast<float>(count);
    } else {
      strand->confidence[k] = 0;
    }
  }
  moved = SmoothPolyline(std::move(moved), o.smoothing_iterations);
  // Limited stretch: each segment back into its bounds, moving both ends half the way.
  const float lo = static_cast<float>((1 - o.max_stretch) * o.tracing.resample_m);
  const float hi = static_cast<float>((1 + o.max_stretch) * o.tracing.resample_m);
  for (int pass = 0; pass < 4; ++pass) {
    for (size_t k = 1; k < n; ++k) {
      Eigen::Vector3f d = moved[k] - moved[k - 1];
      const float len = d.norm();
      if (len <= 0 || (len >= lo && len <= hi)) continue;
      const float target = std::clamp(len, lo, hi);
      const Eigen::Vector3f fix = 0.5f * (len - target) / len * d;
      moved[k - 1] += fix;
      moved[k] -= fix;
    }
  }
  strand->points = std::move(moved);
  return supported;
}

Strand NewStrand(int id, const std::vector<Eigen::Vector3f>& points, const OrientedPoints& cloud,
                 const PointGrid& grid, const StrandTrackerOptions& o) {
  Strand strand;
  strand.id = id;
  strand.points = points;
  strand.directions = PolylineTangents(points);
  strand.confidence.assign(points.size(), 0.0f);
  strand.velocity.assign(points.size(), Eigen::Vector3f::Zero());
  // Confidence as the refinement measures it, without moving the points.
  StrandTrackerOptions measure = o;
  measure.refine_rate = 0;
  measure.smoothing_iterations = 0;
  measure.max_stretch = 1e6;  // no length fix either
  Strand copy = strand;
  Refine(&copy, cloud, grid, measure);
  strand.confidence = copy.confidence;
  return strand;
}

}  // namespace

void StrandTrackerOptions::Validate() const {
  const char* kName = "StrandTrackerOptions";
  tracing.Validate();
  RequireOption(carry_neighbors >= 1 && carry_neighbors <= 16, kName, "carry_neighbors",
                carry_neighbors, "must be in [1, 16]");
  RequireOption(refine_radius_m > 0 && refine_radius_m <= 0.02, kName, "refine_radius_m",
                refine_radius_m, "must be in (0, 0.02]");
  RequireOption(refine_max_angle_deg > 0 && refine_max_angle_deg < 90, kName,
                "refine_max_angle_deg", refine_max_angle_deg, "must be in (0, 90)");
  RequireOption(refine_min_support >= 1, kName, "refine_min_support", refine_min_support,
                "must be >= 1");
  RequireOption(refine_rate > 0 && refine_rate <= 1, kName, "refine_rate", refine_rate,
                "must be in (0, 1]");
  RequireOption(smoothing_iterations >= 0 && smoothing_iterations <= 100, kName,
                "smoothing_iterations", smoothing_iterations, "must be in [0, 100]");
  RequireOption(max_stretch > 0 && max_stretch < 1, kName, "max_stretch", max_stretch,
                "must be in (0, 1)");
  RequireOption(min_support_share >= 0 && min_support_share <= 1, kName, "min_support_share",
                min_support_share, "must be in [0, 1]");
  RequireOption(retire_after_frames >= 1, kName, "retire_after_frames", retire_after_frames,
                "must be >= 1");
  RequireOption(forget_after_frames >= 0, kName, "forget_after_frames", forget_after_frames,
                "must be >= 0");
  RequireOption(keyframe_interval >= 0, kName, "keyframe_interval", keyframe_interval,
                "must be >= 0");
}

StrandSet StepStrands(const StrandSet* previous, int frame, double time_s,
                      const OrientedPoints& points,
                      const std::vector<Eigen::Vector3f>& template_before,
                      const std::vector<Eigen::Vector3f>& template_now, bool tracker_key_frame,
                      const StrandTrackerOptions& options, StrandStepSummary* summary) {
  options.Validate();
  if (template_before.size() != template_now.size()) {
    throw MismatchError("strand tracking",
                        "the template has " + std::to_string(template_before.size()) +
                            " vertices before and " + std::to_string(template_now.size()) + " now");
  }
  StrandStepSummary local;
  StrandStepSummary& sum = summary != nullptr ? *summary : local;
  sum = {};
  PointGrid grid(options.refine_radius_m);
  for (int i = 0; i < points.size(); ++i) grid.Insert(i, points.positions[i]);

  StrandSet set;
  set.frame = frame;
  set.time_s = time_s;
  int supported_points = 0, active_points = 0;
  if (previous != nullptr) {
    set.next_id = previous->next_id;
    set.strands = previous->strands;
    std::vector<Eigen::Vector3f> all;
    for (const Strand& s : set.strands) all.insert(all.end(), s.points.begin(), s.points.end());
    const auto displacement =
        CarryDisplacements(all, template_before, template_now, options.carry_neighbors);
    const float dt = static_cast<float>(time_s - previous->time_s);
    size_t q = 0;
    for (Strand& s : set.strands) {
      const std::vector<Eigen::Vector3f> before = s.points;
      for (auto& p : s.points) p += displacement[q++];
      if (s.active) {
        const int supported = Refine(&s, points, grid, options);
        active_points += static_cast<int>(s.points.size());
        supported_points += supported;
        if (supported < options.min_support_share * static_cast<double>(s.points.size())) {
          ++s.unsupported_frames;
          ++sum.unsupported;
          if (s.unsupported_frames >= options.retire_after_frames) {
            s.active = false;
            ++sum.retired;
          }
        } else {
          s.unsupported_frames = 0;
        }
      } else {
        std::fill(s.confidence.begin(), s.confidence.end(), 0.0f);
        ++s.unsupported_frames;
      }
      s.directions = PolylineTangents(s.points);
      for (size_t k = 0; k < s.points.size(); ++k) {
        s.velocity[k] =
            dt > 0 ? Eigen::Vector3f((s.points[k] - before[k]) / dt) : Eigen::Vector3f::Zero();
      }
    }
  }
  if (options.forget_after_frames > 0) {
    const int limit = options.retire_after_frames + options.forget_after_frames;
    const auto gone = [&](const Strand& s) { return !s.active && s.unsupported_frames >= limit; };
    const size_t before = set.strands.size();
    set.strands.erase(std::remove_if(set.strands.begin(), set.strands.end(), gone),
                      set.strands.end());
    sum.forgotten = static_cast<int>(before - set.strands.size());
  }
  sum.key_frame = previous == nullptr || tracker_key_frame ||
                  (options.keyframe_interval > 0 && frame % options.keyframe_interval == 0);
  if (sum.key_frame) {
    std::vector<Eigen::Vector3f> covered, covered_directions;
    for (const Strand& s : set.strands) {
      if (!s.active) continue;
      covered.insert(covered.end(), s.points.begin(), s.points.end());
      covered_directions.insert(covered_directions.end(), s.directions.begin(), s.directions.end());
    }
    const auto traced =
        TraceStrands(points, options.tracing, &sum.tracing, covered, covered_directions);
    for (const auto& polyline : traced) {
      set.strands.push_back(NewStrand(set.next_id++, polyline, points, grid, options));
      ++sum.born;
    }
  }
  sum.strands = static_cast<int>(set.strands.size());
  sum.active = set.NumActive();
  sum.supported_share =
      active_points > 0 ? static_cast<double>(supported_points) / active_points : 0.0;
  return set;
}

}  // namespace hair4d
