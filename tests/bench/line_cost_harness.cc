// Issue 18, step 0: does a line-shaped cost place hair pixels better than a window cost
// when the true depth is known to ±4 mm? (docs/notes/2026-12-19-strand-stereo-evidence.md)
//
//   line_cost_harness CAPTURE FRAME REFERENCE MODE [key=value ...]
//
// For every reference pixel that the capture's mask and the true hair share, the search
// covers depths ±band_mm around the 5×5 median of the true depth, step_mm apart, and keeps
// the lowest cost (winner-take-all). MODE:
//   window     fronto-parallel (2r+1)² colour-free NCC, best 2 of 3 views (r = radius)
//   line       the line cost, tangent in the plane of the estimated 2D orientation, φ over
//              `angles` values in [−max_angle_deg, max_angle_deg]
//   line_true  the line cost with the true 3D tangent of the strand the pixel centre hits
// keys: band_mm (4), step_mm (0.5), radius (2), angles (37), max_angle_deg (80), K (5),
// spacing (1), width (1), w (0.5: photometric weight), views_kept (2), stride (1: pixels).
// Prints the per-pixel depth error against the pixel-centre truth, the share within 2 mm,
// hair4d eval's accuracy / completeness of the map, and the 3D direction error.
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <functional>
#include <iostream>
#include <map>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <string>

#include "core/eval/depth_eval.h"
#include "core/io/capture_reader.h"
#include "core/io/exr_map.h"
#include "core/io/vtk_polydata.h"
#include "core/stereo/frame_stereo.h"
#include "core/stereo/line_cost.h"
#include "core/stereo/strand_direction.h"
#include "core/util/file_util.h"
#include "core/util/parallel_for.h"
#include "core/util/statistics.h"
#include "tests/bench/harness_main.h"

namespace hair4d {
namespace {

struct Args {
  std::map<std::string, double> values{
      {"band_mm", 4}, {"step_mm", 0.5}, {"radius", 2},       {"angles", 37}, {"max_angle_deg", 80},
      {"K", 5},       {"spacing", 1},   {"width", 1},        {"w", 0.5},     {"views_kept", 2},
      {"stride", 1},  {"sigma", 3},     {"residual_deg", 20}};
  double operator[](const std::string& k) const { return values.at(k); }
};

// Fronto-parallel window NCC cost, best `kept` of the other views ((1 − NCC) / 2).
float WindowCost(const std::vector<Camera>& cams, const std::vector<cv::Mat>& greys, int ref, int x,
                 int y, double z, int r, int kept) {
  const int n = (2 * r + 1) * (2 * r + 1);
  std::vector<float> a(n), b(n);
  std::vector<Eigen::Vector3d> pts(n);
  int i = 0;
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx, ++i) {
      const int xx = std::clamp(x + dx, 0, cams[ref].width - 1);
      const int yy = std::clamp(y + dy, 0, cams[ref].height - 1);
      a[i] = greys[ref].at<float>(yy, xx);
      pts[i] = cams[ref].BackProject(Eigen::Vector2d(x + dx, y + dy), z);
    }
  }
  std::vector<float> costs;
  for (size_t j = 0; j < cams.size(); ++j) {
    if (static_cast<int>(j) == ref) continue;
    bool ok = true;
    for (int k = 0; k < n && ok; ++k) {
      const auto q = cams[j].Project(pts[k]);
      if (!q || !cams[j].InImage(*q, 0.5)) {
        ok = false;
        break;
      }
      cv::Mat patch;
      cv::getRectSubPix(greys[j], cv::Size(1, 1), cv::Point2f(q->x(), q->y()), patch);
      b[k] = patch.at<float>(0, 0);
    }
    if (!ok) {
      costs.push_back(1.0f);
      continue;
    }
    double ma = 0, mb = 0;
    for (int k = 0; k < n; ++k) ma += a[k], mb += b[k];
    ma /= n, mb /= n;
    double aa = 0, bb = 0, ab = 0;
    for (int k = 0; k < n; ++k) {
      aa += (a[k] - ma) * (a[k] - ma);
      bb += (b[k] - mb) * (b[k] - mb);
      ab += (a[k] - ma) * (b[k] - mb);
    }
    costs.push_back(aa < 1e-9 || bb < 1e-9 ? 1.0f
                                           : static_cast<float>((1 - ab / std::sqrt(aa * bb)) / 2));
  }
  std::sort(costs.begin(), costs.end());
  double s = 0;
  for (int k = 0; k < kept; ++k) s += costs[k];
  return static_cast<float>(s / kept);
}

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double c = std::min(1.0, std::abs(a.normalized().dot(b.normalized())));
  return std::acos(c) * 180.0 / M_PI;
}

int Main(int argc, char** argv) {
  if (argc < 5) {
    std::cerr << "usage: line_cost_harness CAPTURE FRAME REFERENCE MODE [key=value ...]\n";
    return 2;
  }
  const std::filesystem::path capture = argv[1];
  const int frame = std::stoi(argv[2]);
  const std::string ref_name = argv[3];
  const std::string mode = argv[4];
  Args args;
  for (int i = 5; i < argc; ++i) {
    const std::string kv = argv[i];
    const auto eq = kv.find('=');
    if (eq == std::string::npos || !args.values.count(kv.substr(0, eq))) {
      std::cerr << "unknown argument " << kv << "\n";
      return 2;
    }
    args.values[kv.substr(0, eq)] = std::stod(kv.substr(eq + 1));
  }

  CaptureReader reader = CaptureReader::Open(capture);
  const Rig& rig = reader.rig();
  const int ref = *rig.FindCamera(ref_name);
  const FrameSet set = reader.Read(frame);
  FrameStereo stereo(rig, FrameStereoOptions());
  stereo.SetFrame(set.images, set.masks);
  std::vector<cv::Mat> greys;
  std::vector<OrientationField> fields;
  for (size_t i = 0; i < rig.cameras.size(); ++i) {
    greys.push_back(GreyImage(set.images[i]));
    fields.push_back(stereo.pyramids()[i].levels[0]);
  }

  const std::filesystem::path truth_dir = capture / "groundtruth";
  const std::filesystem::path truth_path =
      truth_dir / "depth" / ref_name / FrameFileName(frame, ".exr");
  const ExrImage truth = ReadExr(truth_path);
  const cv::Mat true_z = truth.Channel("Z", truth_path.string());
  cv::Mat hair;
  cv::Mat hair_f;
  truth.Channel("hair", truth_path.string()).convertTo(hair_f, CV_32F);
  cv::compare(hair_f, 0.5, hair, cv::CMP_GT);
  cv::Mat strand_ids;
  truth.Channel("strand_id", truth_path.string()).convertTo(strand_ids, CV_32S);
  const PolyData strands = ReadPolyData(truth_dir / "strands" / FrameFileName(frame, ".vtp"));
  const StrandDistance strand_index(strands.points, strands.lines, kStrandSpacing_m);
  const PointArray* sid = strands.FindArray("strand_id");
  std::map<int, int> line_of_strand;
  for (size_t l = 0; l < strands.lines.size(); ++l) {
    line_of_strand[static_cast<int>(sid->values[strands.lines[l][0]])] = static_cast<int>(l);
  }
  const cv::Mat smoothed = MedianSmoothedTruth(true_z, hair, 5);
  // Per view, the strand each pixel centre hits (to count the views that see the
  // reference pixel's own strand point).
  std::vector<cv::Mat> view_ids(rig.cameras.size()), view_z(rig.cameras.size());
  for (size_t j = 0; j < rig.cameras.size(); ++j) {
    const auto pj = truth_dir / "depth" / rig.cameras[j].name / FrameFileName(frame, ".exr");
    const ExrImage tj = ReadExr(pj);
    tj.Channel("strand_id", pj.string()).convertTo(view_ids[j], CV_32S);
    view_z[j] = tj.Channel("Z", pj.string()).clone();
  }
  const Camera& cam = rig.cameras[ref];
  const cv::Mat& mask = fields[ref].mask;

  LineCostOptions line_options;
  line_options.half_samples = static_cast<int>(args["K"]);
  line_options.sample_spacing_px = args["spacing"];
  line_options.width_samples = static_cast<int>(args["width"]);
  line_options.photometric_weight = args["w"];
  line_options.views_kept = static_cast<int>(args["views_kept"]);
  const LineCost line_cost(rig.cameras, greys, fields, ref, line_options);

  const double band = args["band_mm"] * 1e-3, step = args["step_mm"] * 1e-3;
  const int steps = static_cast<int>(std::round(band / step));
  const int n_angles = static_cast<int>(args["angles"]);
  const double max_angle = args["max_angle_deg"] * M_PI / 180.0;
  const int stride = static_cast<int>(args["stride"]);
  cv::Mat depth(cam.height, cam.width, CV_32F, cv::Scalar(std::nanf("")));
  std::vector<std::vector<double>> row_dz(cam.height), row_dir(cam.height),
      row_dir_true(cam.height);
  std::atomic<int> unseen{0};
  struct PixelRecord {
    double dz, cost, random_dz;
    int same_strand_views;
  };
  std::vector<std::vector<PixelRecord>> records(cam.height);

  auto true_tangent = [&](int x, int y, Eigen::Vector3d* t_world) {
    const int id = strand_ids.at<int>(y, x) - 1;
    const auto it = line_of_strand.find(id);
    if (id < 0 || it == line_of_strand.end()) return false;
    const Eigen::Vector3d p = cam.BackProject(Eigen::Vector2d(x, y), true_z.at<float>(y, x));
    const auto& line = strands.lines[it->second];
    double best = 1e9;
    for (size_t s = 0; s + 1 < line.size(); ++s) {
      const Eigen::Vector3d a = strands.points[line[s]], b = strands.points[line[s + 1]];
      const Eigen::Vector3d ab = b - a;
      const double f = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
      const double d = (a + f * ab - p).norm();
      if (d < best) best = d, *t_world = ab.normalized();
    }
    return best < 1e8;
  };

  // Source views whose pixel centre hits the strand reference pixel (x, y) hits, within
  // 2 mm of the same depth: the views that see the pixel's own strand point.
  auto own_strand_views = [&](int x, int y) {
    const Eigen::Vector3d X = cam.BackProject(Eigen::Vector2d(x, y), true_z.at<float>(y, x));
    int same = 0;
    for (size_t j = 0; j < rig.cameras.size(); ++j) {
      if (static_cast<int>(j) == ref) continue;
      const auto q = rig.cameras[j].Project(X);
      if (!q || !rig.cameras[j].InImage(*q)) continue;
      const int qx = static_cast<int>(std::lround(q->x()));
      const int qy = static_cast<int>(std::lround(q->y()));
      if (view_ids[j].at<int>(qy, qx) == strand_ids.at<int>(y, x) &&
          std::abs(view_z[j].at<float>(qy, qx) - rig.cameras[j].CamFromWorld(X).z()) < 2e-3) {
        ++same;
      }
    }
    return same;
  };

  // mode curve: the mean cost at z_true + δ (true tangent), by the views that see the
  // pixel's own strand point.
  constexpr int kCurve = 25;
  std::vector<std::array<double, kCurve>> curve_sum(4);
  std::vector<int> curve_n(4, 0);
  std::mutex curve_mutex;
  if (mode == "directions") {
    // 3D directions triangulated from the views' fields at the 5×5-median true depth.
    std::vector<OrientationField> dir_fields = fields;
    if (args["sigma"] > 0) {
      for (auto& f : dir_fields)
        f = SmoothOrientationField(f, args["sigma"], SmoothedConfidence::kCoherence);
    }
    StrandDirectionOptions dir_options;
    dir_options.max_residual_deg = args["residual_deg"];
    cv::Mat at = smoothed.clone();
    at.setTo(std::nanf(""), ~mask);
    StrandDirectionSummary summary;
    const StrandDirectionMap map =
        EstimateStrandDirections(rig.cameras, dir_fields, ref, at, dir_options, &summary);
    std::vector<double> errors, confident;
    std::vector<std::pair<float, double>> by_confidence;
    for (int y = 0; y < cam.height; ++y) {
      for (int x = 0; x < cam.width; ++x) {
        const cv::Vec3f d = map.direction.at<cv::Vec3f>(y, x);
        if (!std::isfinite(d[0]) || !hair.at<uchar>(y, x)) continue;
        Eigen::Vector3d t_true;
        if (!true_tangent(x, y, &t_true)) continue;
        errors.push_back(AngleDeg(Eigen::Vector3d(d[0], d[1], d[2]), t_true));
        by_confidence.push_back({map.confidence.at<float>(y, x), errors.back()});
      }
    }
    // Yardstick: the true tangents averaged (as t tᵀ) over the hair pixels of a 5×5 box.
    std::vector<double> yard;
    cv::Mat tangents(cam.height, cam.width, CV_32FC3, cv::Scalar(0, 0, 0));
    for (int y = 0; y < cam.height; ++y) {
      for (int x = 0; x < cam.width; ++x) {
        Eigen::Vector3d t;
        if (hair.at<uchar>(y, x) && true_tangent(x, y, &t))
          tangents.at<cv::Vec3f>(y, x) = cv::Vec3f(t.x(), t.y(), t.z());
      }
    }
    for (int y = 2; y < cam.height - 2; y += 2) {
      for (int x = 2; x < cam.width - 2; x += 2) {
        const cv::Vec3f c = tangents.at<cv::Vec3f>(y, x);
        if (c[0] == 0 && c[1] == 0 && c[2] == 0) continue;
        Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
        for (int dy = -2; dy <= 2; ++dy)
          for (int dx = -2; dx <= 2; ++dx) {
            const cv::Vec3f v = tangents.at<cv::Vec3f>(y + dy, x + dx);
            const Eigen::Vector3d e(v[0], v[1], v[2]);
            m += e * e.transpose();
          }
        const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(m);
        yard.push_back(AngleDeg(es.eigenvectors().col(2), Eigen::Vector3d(c[0], c[1], c[2])));
      }
    }
    std::printf("  yardstick (true tangents averaged over 5x5): median %.1f p90 %.1f deg\n",
                Quantile(yard, 0.5), Quantile(yard, 0.9));
    std::sort(by_confidence.begin(), by_confidence.end());
    for (size_t i = by_confidence.size() / 2; i < by_confidence.size(); ++i)
      confident.push_back(by_confidence[i].second);
    std::printf(
        "directions sigma=%g residual=%g: %d of %d pixels (too few views %d, low confidence %d, "
        "dropped a view %d)\n",
        args["sigma"], args["residual_deg"], summary.direction_pixels, summary.depth_pixels,
        summary.too_few_views, summary.low_confidence, summary.dropped_view_pixels);
    std::printf(
        "  error vs the true tangent: median %.1f p90 %.1f deg; upper half by confidence %.1f "
        "deg\n",
        Quantile(errors, 0.5), Quantile(errors, 0.9), Quantile(confident, 0.5));
    return 0;
  }
  ParallelForEach(0, cam.height / stride, 2, Split::kInterleaved, [&](int yi) {
    const int y = yi * stride;
    for (int x = 0; x < cam.width; x += stride) {
      if (!hair.at<uchar>(y, x) || !mask.at<uchar>(y, x)) continue;
      const float zs = smoothed.at<float>(y, x);
      if (!std::isfinite(zs)) continue;
      const Eigen::Vector2d p(x, y);
      Eigen::Vector3d t_true_world = Eigen::Vector3d::UnitX();
      const bool has_true = true_tangent(x, y, &t_true_world);
      const Eigen::Vector3d t_true = cam.R * t_true_world;
      if (mode == "curve_true" || mode == "curve_window") {
        if (!has_true) continue;
        const double z0 = true_z.at<float>(y, x);
        std::array<double, kCurve> c{};
        bool ok = true;
        for (int i = 0; i < kCurve && ok; ++i) {
          const double z = z0 + (i - kCurve / 2) * step;
          if (mode == "curve_window") {
            c[i] =
                WindowCost(rig.cameras, greys, ref, x, y, z, static_cast<int>(args["radius"]), 2);
          } else {
            const LineCostValue v = line_cost.Cost(p, z, t_true);
            ok = v.views_seen > 0;
            c[i] = v.cost;
          }
        }
        if (!ok) continue;
        const int same = own_strand_views(x, y);
        std::lock_guard<std::mutex> lock(curve_mutex);
        for (int i = 0; i < kCurve; ++i) curve_sum[same][i] += c[i];
        ++curve_n[same];
        continue;
      }
      float best = 2.0f;
      double best_z = std::nan(""), best_phi = 0;
      const double theta = fields[ref].theta.at<float>(y, x);
      for (int i = -steps; i <= steps; ++i) {
        const double z = zs + i * step;
        if (mode == "centre" || mode == "random") {
          if (i != 0) continue;
          best_z = mode == "centre"
                       ? zs
                       : zs + band * (2.0 * ((x * 7919 + y * 104729) % 1000) / 999.0 - 1.0);
          break;
        }
        if (mode == "window") {
          const float c =
              WindowCost(rig.cameras, greys, ref, x, y, z, static_cast<int>(args["radius"]), 2);
          if (c < best) best = c, best_z = z;
        } else if (mode == "line_true") {
          if (!has_true) break;
          const LineCostValue v = line_cost.Cost(p, z, t_true);
          if (v.views_seen > 0 && v.cost < best) best = v.cost, best_z = z;
        } else {
          for (int a = 0; a < n_angles; ++a) {
            const double phi =
                n_angles == 1 ? 0.0 : -max_angle + 2 * max_angle * a / (n_angles - 1);
            const LineCostValue v = line_cost.Cost(p, z, LineTangentInCam(cam, p, theta, z, phi));
            if (v.views_seen > 0 && v.cost < best) best = v.cost, best_z = z, best_phi = phi;
          }
        }
      }
      if (!std::isfinite(best_z)) {
        ++unseen;
        continue;
      }
      depth.at<float>(y, x) = static_cast<float>(best_z);
      row_dz[y].push_back(std::abs(best_z - true_z.at<float>(y, x)) * 1e3);
      {
        const int same = own_strand_views(x, y);
        const double rz = zs + band * (2.0 * ((x * 7919 + y * 104729) % 1000) / 999.0 - 1.0);
        records[y].push_back(
            {row_dz[y].back(), best, std::abs(rz - true_z.at<float>(y, x)) * 1e3, same});
      }
      if (has_true && mode == "line") {
        const Eigen::Vector3d t = LineTangentInCam(cam, p, theta, best_z, best_phi);
        row_dir[y].push_back(AngleDeg(t, t_true));
        // The best the plane Π_p allows: the true tangent's angle to the plane.
        const Eigen::Vector3d a = LineTangentInCam(cam, p, theta, best_z, 0.0);
        const Eigen::Vector3d b = LineTangentInCam(cam, p, theta, best_z, M_PI / 2 - 1e-6);
        const Eigen::Vector3d normal = a.cross(b).normalized();
        row_dir_true[y].push_back(std::asin(std::min(1.0, std::abs(normal.dot(t_true)))) * 180 /
                                  M_PI);
      }
    }
  });
  if (mode == "curve_true" || mode == "curve_window") {
    for (int v = 0; v < 4; ++v) {
      std::printf("views %d n %5d:", v, curve_n[v]);
      for (int i = 0; i < kCurve; ++i)
        std::printf(" %.3f", curve_sum[v][i] / std::max(1, curve_n[v]));
      std::printf("\n");
    }
    return 0;
  }
  std::vector<double> dz, dir, dir_plane;
  for (int y = 0; y < cam.height; ++y) {
    dz.insert(dz.end(), row_dz[y].begin(), row_dz[y].end());
    dir.insert(dir.end(), row_dir[y].begin(), row_dir[y].end());
    dir_plane.insert(dir_plane.end(), row_dir_true[y].begin(), row_dir_true[y].end());
  }
  const double within2 = dz.empty() ? 0 : std::count_if(dz.begin(), dz.end(), [](double v) {
                                            return v <= 2.0;
                                          }) / static_cast<double>(dz.size());
  const DepthScores s = ScoreDepthMap(cam, depth, true_z, hair, strand_index);
  std::printf("%s", mode.c_str());
  for (const auto& [k, v] : args.values) std::printf(" %s=%g", k.c_str(), v);
  const double within5 = dz.empty() ? 0 : std::count_if(dz.begin(), dz.end(), [](double v) {
                                            return v <= 5.0;
                                          }) / static_cast<double>(dz.size());
  std::printf(
      "\n  pixels %zu (unseen %d)  per-pixel dz median %.2f mm p90 %.2f, within 2 / 5 mm %.1f / "
      "%.1f %%\n",
      dz.size(), unseen.load(), Quantile(dz, 0.5), Quantile(dz, 0.9), 100 * within2, 100 * within5);
  std::printf("  accuracy %.2f / %.2f mm, precision %.1f %%, completeness %.1f / %.1f %%\n",
              s.accuracy_median_mm, s.accuracy_p90_mm, 100 * s.accuracy_within_2mm,
              100 * s.completeness_2mm, 100 * s.completeness_5mm);
  {
    std::vector<PixelRecord> all;
    for (const auto& r : records) all.insert(all.end(), r.begin(), r.end());
    std::vector<double> costs;
    for (const auto& r : all) costs.push_back(r.cost);
    std::vector<double> cuts;
    for (double q : {0.25, 0.5, 0.75}) cuts.push_back(Quantile(costs, q));
    auto report = [&](const std::string& label,
                      const std::function<bool(const PixelRecord&)>& keep) {
      std::vector<double> d, rd;
      for (const auto& r : all) {
        if (keep(r)) d.push_back(r.dz), rd.push_back(r.random_dz);
      }
      if (d.empty()) return;
      const double w2 =
          std::count_if(d.begin(), d.end(), [](double v) { return v <= 2; }) / double(d.size());
      std::printf("  %-28s n %6zu  dz median %.2f mm (random %.2f), within 2 mm %.1f %%\n",
                  label.c_str(), d.size(), Quantile(d, 0.5), Quantile(rd, 0.5), 100 * w2);
    };
    report("cost in lowest quarter", [&](const PixelRecord& r) { return r.cost <= cuts[0]; });
    report("cost in highest quarter", [&](const PixelRecord& r) { return r.cost > cuts[2]; });
    for (int v = 0; v <= 3; ++v) {
      report("own strand seen by " + std::to_string(v) + " views",
             [&](const PixelRecord& r) { return r.same_strand_views == v; });
    }
  }
  if (!dir.empty()) {
    std::printf(
        "  direction error median %.1f p90 %.1f deg (true tangent off the plane: median %.1f)\n",
        Quantile(dir, 0.5), Quantile(dir, 0.9), Quantile(dir_plane, 0.5));
  }
  return 0;
}

}  // namespace
}  // namespace hair4d

int main(int argc, char** argv) { return hair4d::RunHarness(hair4d::Main, argc, argv); }
