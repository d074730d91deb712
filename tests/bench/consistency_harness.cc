// Issue 18: how much would a multi-view consistency check on today's depth maps gain?
// (docs/notes/2026-12-19-strand-stereo-evidence.md)
//
//   consistency_harness CAPTURE OUT FRAME REFERENCE [max_px max_rel min_views ...]
//
// OUT holds depth maps of every camera (`hair4d reconstruct --all-references`). A pixel of
// the reference map is kept when at least min_views other maps agree: its point projected
// into view j (nearest pixel) meets j's depth there within max_rel (relative), and j's point
// projects back within max_px of the pixel. Prints hair4d eval's figures before and after,
// and those of an oracle that drops every pixel more than 4 mm from the 5×5-median truth.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>

#include "core/eval/depth_eval.h"
#include "core/io/exr_map.h"
#include "core/io/rig_json.h"
#include "core/io/vtk_polydata.h"
#include "core/util/file_util.h"
#include "core/util/statistics.h"
#include "tests/bench/harness_main.h"

namespace hair4d {
namespace {

void Print(const std::string& label, const Camera& cam, const cv::Mat& depth, const cv::Mat& z,
           const cv::Mat& hair, const StrandDistance& strands) {
  const DepthScores s = ScoreDepthMap(cam, depth, z, hair, strands);
  const double p = s.accuracy_within_2mm, r = s.completeness_2mm;
  std::printf(
      "%-34s valid %6d  acc %.2f / %.2f mm  precision %.1f %%  compl %.1f / %.1f %%  F %.1f %%  "
      "per-pixel %.2f mm\n",
      label.c_str(), s.valid_pixels, s.accuracy_median_mm, s.accuracy_p90_mm, 100 * p, 100 * r,
      100 * s.completeness_5mm, p + r > 0 ? 200 * p * r / (p + r) : 0.0, s.depth_error_median_mm);
}

int Main(int argc, char** argv) {
  if (argc < 5) {
    std::cerr
        << "usage: consistency_harness CAPTURE OUT FRAME REFERENCE [max_px max_rel min_views]...\n";
    return 2;
  }
  const std::filesystem::path capture = argv[1], out = argv[2];
  const int frame = std::stoi(argv[3]);
  const Rig rig = ReadRigJson(capture / "rig.json");
  const int ref = *rig.FindCamera(argv[4]);
  std::vector<cv::Mat> maps;
  for (const Camera& c : rig.cameras) {
    maps.push_back(ReadDepthMap(out / "depth" / c.name / FrameFileName(frame, ".exr")).depth_m);
  }
  const auto truth_path =
      capture / "groundtruth" / "depth" / argv[4] / FrameFileName(frame, ".exr");
  const ExrImage truth = ReadExr(truth_path);
  const cv::Mat z = truth.Channel("Z", truth_path.string());
  cv::Mat hair_f, hair;
  truth.Channel("hair", truth_path.string()).convertTo(hair_f, CV_32F);
  cv::compare(hair_f, 0.5, hair, cv::CMP_GT);
  const PolyData strands =
      ReadPolyData(capture / "groundtruth" / "strands" / FrameFileName(frame, ".vtp"));
  const StrandDistance index(strands.points, strands.lines, kStrandSpacing_m);
  const Camera& cam = rig.cameras[ref];
  Print("as reconstructed", cam, maps[ref], z, hair, index);

  const cv::Mat smoothed = MedianSmoothedTruth(z, hair, 5);
  cv::Mat oracle = maps[ref].clone();
  for (int y = 0; y < oracle.rows; ++y) {
    for (int x = 0; x < oracle.cols; ++x) {
      const float d = oracle.at<float>(y, x), s = smoothed.at<float>(y, x);
      if (std::isfinite(d) && (!std::isfinite(s) || std::abs(d - s) > 4e-3)) {
        oracle.at<float>(y, x) = std::nanf("");
      }
    }
  }
  Print("oracle: within 4 mm of the truth", cam, oracle, z, hair, index);

  for (int radius : {2, 5, 10, 20}) {
    // The map's median over the valid pixels of a (2r+1)² window, at its valid pixels.
    cv::Mat filtered = maps[ref].clone();
    std::vector<double> window;
    for (int y = 0; y < filtered.rows; ++y) {
      for (int x = 0; x < filtered.cols; ++x) {
        if (!std::isfinite(maps[ref].at<float>(y, x))) continue;
        window.clear();
        for (int dy = -radius; dy <= radius; ++dy) {
          for (int dx = -radius; dx <= radius; ++dx) {
            const int xx = x + dx, yy = y + dy;
            if (xx < 0 || yy < 0 || xx >= filtered.cols || yy >= filtered.rows) continue;
            const float v = maps[ref].at<float>(yy, xx);
            if (std::isfinite(v)) window.push_back(v);
          }
        }
        filtered.at<float>(y, x) = static_cast<float>(Quantile(window, 0.5));
      }
    }
    Print("median " + std::to_string(2 * radius + 1) + "x" + std::to_string(2 * radius + 1), cam,
          filtered, z, hair, index);
    int in_band = 0, n = 0;
    for (int y = 0; y < filtered.rows; ++y) {
      for (int x = 0; x < filtered.cols; ++x) {
        const float d = filtered.at<float>(y, x), t = smoothed.at<float>(y, x);
        if (!std::isfinite(d) || !std::isfinite(t)) continue;
        ++n;
        in_band += std::abs(d - t) <= 4e-3;
      }
    }
    std::printf("  within 4 mm of the 5x5 truth: %.1f %% of %d\n", 100.0 * in_band / std::max(1, n),
                n);
  }
  for (int a = 5; a + 2 < argc; a += 3) {
    const double max_px = std::stod(argv[a]), max_rel = std::stod(argv[a + 1]);
    const int min_views = std::stoi(argv[a + 2]);
    cv::Mat kept = maps[ref].clone();
    for (int y = 0; y < kept.rows; ++y) {
      for (int x = 0; x < kept.cols; ++x) {
        const float d = kept.at<float>(y, x);
        if (!std::isfinite(d)) continue;
        const Eigen::Vector3d X = cam.BackProject(Eigen::Vector2d(x, y), d);
        int agree = 0;
        for (size_t j = 0; j < rig.cameras.size(); ++j) {
          if (static_cast<int>(j) == ref) continue;
          const Camera& cj = rig.cameras[j];
          const auto q = cj.Project(X);
          if (!q || !cj.InImage(*q)) continue;
          const int qx = static_cast<int>(std::lround(q->x())),
                    qy = static_cast<int>(std::lround(q->y()));
          const float dj = maps[j].at<float>(qy, qx);
          if (!std::isfinite(dj)) continue;
          const double zj = cj.CamFromWorld(X).z();
          if (std::abs(dj - zj) > max_rel * zj) continue;
          const auto back = cam.Project(cj.BackProject(Eigen::Vector2d(qx, qy), dj));
          if (!back || (*back - Eigen::Vector2d(x, y)).norm() > max_px) continue;
          ++agree;
        }
        if (agree < min_views) kept.at<float>(y, x) = std::nanf("");
      }
    }
    Print("consistent: " + std::string(argv[a]) + " px, " + argv[a + 1] + ", " + argv[a + 2] +
              " views",
          cam, kept, z, hair, index);
  }
  return 0;
}

}  // namespace
}  // namespace hair4d

int main(int argc, char** argv) { return hair4d::RunHarness(hair4d::Main, argc, argv); }
