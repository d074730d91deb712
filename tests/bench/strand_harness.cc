// Issue 19: the strands traced from one frame's oriented points, scored against the
// capture's true strands, for tuning the tracer without running the stereo again
// (docs/notes/2026-12-20-strands.md).
//
//   strand_harness CAPTURE RUN_OUT FRAME [key=value ...]
//
// keys: the StrandTracingOptions fields (step_m, support_radius_m, ...). Prints the count,
// lengths, the share of strand length within 2 mm and 20° of a true strand (precision) and
// the share of the oriented points within 2 mm of a traced strand (a coverage proxy).
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <string>

#include "core/eval/strand_distance.h"
#include "core/io/rig_json.h"
#include "core/io/vtk_polydata.h"
#include "core/strands/point_grid.h"
#include "core/strands/strand_tracing.h"
#include "core/util/statistics.h"
#include "pipeline/output_folder.h"
#include "tests/bench/harness_main.h"

namespace hair4d {
namespace {

void Set(StrandTracingOptions* o, const std::string& key, double v) {
  const std::map<std::string, double*> doubles = {{"step_m", &o->step_m},
                                                  {"support_radius_m", &o->support_radius_m},
                                                  {"max_angle_deg", &o->max_angle_deg},
                                                  {"max_turn_deg", &o->max_turn_deg},
                                                  {"min_seed_confidence", &o->min_seed_confidence},
                                                  {"cover_radius_m", &o->cover_radius_m},
                                                  {"min_length_m", &o->min_length_m},
                                                  {"link_max_gap_m", &o->link_max_gap_m},
                                                  {"link_max_angle_deg", &o->link_max_angle_deg},
                                                  {"resample_m", &o->resample_m}};
  const std::map<std::string, int*> ints = {{"min_support", &o->min_support},
                                            {"max_steps", &o->max_steps},
                                            {"smoothing_iterations", &o->smoothing_iterations}};
  if (doubles.count(key)) {
    *doubles.at(key) = v;
  } else if (ints.count(key)) {
    *ints.at(key) = static_cast<int>(v);
  } else {
    throw std::runtime_error("unknown option " + key);
  }
}

int Main(int argc, char** argv) {
  if (argc < 4) {
    std::cerr << "usage: strand_harness CAPTURE RUN_OUT FRAME [key=value ...]\n";
    return 2;
  }
  namespace fs = std::filesystem;
  const Rig rig = ReadRigJson(fs::path(argv[1]) / "rig.json");
  const OutputFolder run(argv[2], rig);
  const int frame = std::stoi(argv[3]);
  StrandTracingOptions options;
  bool from_file = false;  // score OUT/strands/strands_FRAME.vtp (active strands) instead
  for (int a = 4; a < argc; ++a) {
    const std::string kv = argv[a];
    if (kv == "--file") {
      from_file = true;
      continue;
    }
    const size_t eq = kv.find('=');
    Set(&options, kv.substr(0, eq), std::stod(kv.substr(eq + 1)));
  }
  const OrientedPoints points = run.ReadPoints(frame);
  const auto t0 = std::chrono::steady_clock::now();
  StrandTracingSummary summary;
  std::vector<std::vector<Eigen::Vector3f>> strands;
  if (from_file) {
    for (const Strand& st : run.ReadStrands(frame).strands) {
      if (st.active) strands.push_back(st.points);
    }
  } else {
    strands = TraceStrands(points, options, &summary);
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  char name[32];
  std::snprintf(name, sizeof(name), "%06d.vtp", frame);
  const PolyData truth = ReadPolyData(fs::path(argv[1]) / "groundtruth" / "strands" / name);
  const StrandDistance distance(truth.points, truth.lines);
  double length = 0, good = 0, near = 0, any = 0;
  std::vector<double> histogram(6, 0.0);  // length at distance <1, 1-2, 2-3, 3-5, 5-10, >10 mm
  // "Within 2 mm and 20° of a true strand": some true sample within 2 mm has a tangent
  // within 20° (not only the nearest one).
  const StrandSamples& ts = distance.samples();
  PointGrid truth_grid(0.002);
  std::vector<Eigen::Vector3f> truth_tangent(ts.points.size());
  for (size_t i = 0; i < ts.points.size(); ++i) {
    truth_grid.Insert(static_cast<int>(i), ts.points[i]);
    const auto& line = truth.lines[ts.samples[i].line];
    const int a = line[ts.samples[i].segment], b = line[ts.samples[i].segment + 1];
    truth_tangent[i] = (truth.points[b] - truth.points[a]).normalized().cast<float>();
  }
  const float cos20 = static_cast<float>(std::cos(20 * M_PI / 180));
  const auto near_and_aligned = [&](const Eigen::Vector3f& p, const Eigen::Vector3f& d) {
    bool ok = false;
    truth_grid.ForEachWithin(p, 0.002, [&](int i, const Eigen::Vector3f&, float) {
      if (std::abs(truth_tangent[i].dot(d)) >= cos20) ok = true;
    });
    return ok;
  };
  std::vector<double> lengths;
  PointGrid grid(0.002);
  int n = 0;
  // Per strand: its length, its points' support stats, and its precise share, to see which
  // strand-level figure predicts precision.
  PointGrid cloud(0.002);
  for (int i = 0; i < points.size(); ++i) cloud.Insert(i, points.positions[i]);
  struct Row {
    double length, good, confidence, spread, count;
  };
  std::vector<Row> rows;
  for (const auto& s : strands) {
    Row row{0, 0, 0, 0, 0};
    int samples = 0;
    for (size_t k = 0; k + 1 < s.size(); ++k) {
      const Eigen::Vector3f t = (s[k + 1] - s[k]).normalized();
      double c = 0, spread = 0;
      int m = 0;
      cloud.ForEachWithin(s[k], 0.002, [&](int i, const Eigen::Vector3f& q, float) {
        if (std::abs(points.directions[i].dot(t)) < 0.866f) return;
        Eigen::Vector3f a = q - s[k];
        a -= a.dot(t) * t;
        spread += a.squaredNorm();
        c += points.confidence[i];
        ++m;
      });
      if (m > 0) {
        row.confidence += c / m;
        row.spread += std::sqrt(spread / m);
      }
      row.count += m;
      ++samples;
    }
    if (samples > 0) {
      row.confidence /= samples;
      row.spread /= samples;
      row.count /= samples;
    }
    rows.push_back(row);
  }
  size_t strand_index = 0;
  for (const auto& s : strands) {
    std::vector<Eigen::Vector3f> mids, dirs;
    double l = 0;
    for (size_t k = 1; k < s.size(); ++k) {
      mids.push_back(0.5f * (s[k] + s[k - 1]));
      dirs.push_back((s[k] - s[k - 1]).normalized());
      l += (s[k] - s[k - 1]).norm();
    }
    lengths.push_back(l * 1e3);
    const auto hits = distance.Nearest(mids);
    for (size_t k = 0; k < hits.size(); ++k) {
      const double seg = (s[k + 1] - s[k]).norm();
      length += seg;
      if (hits[k].distance_m <= 0.002) near += seg;
      const double mm = hits[k].distance_m * 1e3;
      histogram[mm < 1 ? 0 : mm < 2 ? 1 : mm < 3 ? 2 : mm < 5 ? 3 : mm < 10 ? 4 : 5] += seg;
      if (near_and_aligned(mids[k], dirs[k])) {
        any += seg;
        rows[strand_index].good += seg;
      }
      rows[strand_index].length += seg;
      if (hits[k].distance_m <= 0.002 &&
          std::abs(hits[k].tangent.dot(dirs[k])) >= std::cos(20 * M_PI / 180))
        good += seg;
    }
    for (const auto& p : s) grid.Insert(n++, p);
    ++strand_index;
  }
  // Precision by quartile of each per-strand figure.
  const auto by_quartile = [&](const char* name, auto key) {
    std::vector<size_t> order(rows.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(),
              [&](size_t a, size_t b) { return key(rows[a]) < key(rows[b]); });
    std::printf("precision by %s quartile:", name);
    for (int q = 0; q < 4; ++q) {
      double l = 0, g = 0, lo = 1e9, hi = -1e9;
      for (size_t i = q * order.size() / 4; i < (q + 1) * order.size() / 4; ++i) {
        l += rows[order[i]].length;
        g += rows[order[i]].good;
        lo = std::min(lo, key(rows[order[i]]));
        hi = std::max(hi, key(rows[order[i]]));
      }
      std::printf("  [%.3g, %.3g] %.1f%% of %.0f mm", lo, hi, 100 * g / std::max(l, 1e-12),
                  l * 1e3);
    }
    std::printf("\n");
  };
  if (!rows.empty()) {
    by_quartile("length", [](const Row& r) { return r.length; });
    by_quartile("confidence", [](const Row& r) { return r.confidence; });
    by_quartile("spread", [](const Row& r) { return r.spread; });
    by_quartile("support count", [](const Row& r) { return r.count; });
  }
  int covered = 0;
  for (const auto& p : points.positions) {
    bool hit = false;
    grid.ForEachWithin(p, 0.002, [&](int, const Eigen::Vector3f&, float) { hit = true; });
    covered += hit;
  }
  // The oriented points' own figures, for comparison.
  int points_near = 0, points_good = 0;
  const auto point_hits = distance.Nearest(points.positions);
  for (size_t i = 0; i < point_hits.size(); ++i) {
    if (point_hits[i].distance_m > 0.002) continue;
    ++points_near;
    if (std::abs(point_hits[i].tangent.dot(points.directions[i])) >= std::cos(20 * M_PI / 180))
      ++points_good;
  }
  std::printf("oriented points: within 2 mm %.1f%%, and 20 deg %.1f%%\n",
              100.0 * points_near / std::max(points.size(), 1),
              100.0 * points_good / std::max(points.size(), 1));
  std::printf(
      "distance histogram (share of length) <1 %.1f%% 1-2 %.1f%% 2-3 %.1f%% 3-5 %.1f%% "
      "5-10 %.1f%% >10 mm %.1f%%\n",
      100 * histogram[0] / length, 100 * histogram[1] / length, 100 * histogram[2] / length,
      100 * histogram[3] / length, 100 * histogram[4] / length, 100 * histogram[5] / length);
  std::printf("stops: support %d turn %d covered %d stalled %d\n", summary.stops_support,
              summary.stops_turn, summary.stops_covered, summary.stops_stalled);
  std::printf(
      "strand length within 2 mm %.1f%%, within 2 mm and 20 deg of some true strand %.1f%%\n",
      100 * near / std::max(length, 1e-12), 100 * any / std::max(length, 1e-12));
  std::printf(
      "points %d seeds %d traced %d short %d links %d strands %d | length median %.1f p90 %.1f "
      "total %.0f mm | precision %.1f%% | points covered %.1f%% | %.2f s\n",
      points.size(), summary.seeds, summary.traced, summary.dropped_short, summary.links,
      summary.strands, Quantile(lengths, 0.5), Quantile(lengths, 0.9), length * 1e3,
      100 * good / std::max(length, 1e-12), 100.0 * covered / std::max(points.size(), 1), seconds);
  return 0;
}

}  // namespace
}  // namespace hair4d

int main(int argc, char** argv) { return hair4d::RunHarness(hair4d::Main, argc, argv); }
