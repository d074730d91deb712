#include "core/stereo/line_fusion.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <optional>
#include <string>

#include "core/util/error.h"
#include "core/util/parallel_for.h"

namespace hair4d {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Pixel p's line: world point and tangent; nullopt when p has none.
struct Line {
  Eigen::Vector3d point;
  Eigen::Vector3d tangent;  // unit
};

std::optional<Line> LineAt(const LineMap& map, int x, int y) {
  const float depth_m = map.depth_m.at<float>(y, x);
  if (!(std::isfinite(depth_m) && depth_m > 0)) return std::nullopt;
  const cv::Vec3f& t = map.direction.at<cv::Vec3f>(y, x);
  const Eigen::Vector3d tangent(t[0], t[1], t[2]);
  const double norm = tangent.norm();
  if (!(std::isfinite(norm) && norm > 0)) return std::nullopt;
  return Line{map.camera.BackProject(Eigen::Vector2d(x, y), depth_m), tangent / norm};
}

// The thresholds of the agreement test, precomputed.
struct Tolerances {
  double max_reprojection_px;
  double max_relative_depth;
  double min_abs_cos;  // cos(max_angle)
};

// The pixel of `to` that `line` (pixel (x, y) of `from`) agrees with, or nullopt (the
// test of the header).
std::optional<cv::Point> Agreeing(const Tolerances& tol, const LineMap& from, int x, int y,
                                  const Line& line, const LineMap& to) {
  const Eigen::Vector3d in_to = to.camera.CamFromWorld(line.point);
  if (in_to.z() <= 1e-9) return std::nullopt;
  const Eigen::Vector2d pixel = to.camera.ProjectCam(in_to);
  if (!to.camera.InImage(pixel)) return std::nullopt;
  // floor(x + 0.5), not lround: InImage admits x = -0.5, which lround takes to -1.
  const cv::Point q(static_cast<int>(std::floor(pixel.x() + 0.5)),
                    static_cast<int>(std::floor(pixel.y() + 0.5)));
  const std::optional<Line> other = LineAt(to, q.x, q.y);
  if (!other) return std::nullopt;
  const double depth_m = to.depth_m.at<float>(q.y, q.x);
  if (std::abs(in_to.z() - depth_m) > tol.max_relative_depth * depth_m) return std::nullopt;
  if (std::abs(line.tangent.dot(other->tangent)) < tol.min_abs_cos) return std::nullopt;
  const std::optional<Eigen::Vector2d> back = from.camera.Project(other->point);
  if (!back || (*back - Eigen::Vector2d(x, y)).norm() > tol.max_reprojection_px) {
    return std::nullopt;
  }
  return q;
}

std::string TypeName(int type) {
  switch (type) {
    case CV_32FC1:
      return "CV_32FC1";
    case CV_32FC3:
      return "CV_32FC3";
    default:
      return "type " + std::to_string(type);
  }
}

void CheckField(const cv::Mat& m, int type, const LineMap& map, const std::string& subject,
                const std::string& field) {
  if (m.type() != type || m.cols != map.camera.width || m.rows != map.camera.height) {
    throw MismatchError(
        subject + "." + field,
        (m.empty()
             ? std::string("empty")
             : TypeName(m.type()) + " " + std::to_string(m.cols) + "x" + std::to_string(m.rows)) +
            ", expected " + TypeName(type) + " " + std::to_string(map.camera.width) + "x" +
            std::to_string(map.camera.height) + " (the camera's size)");
  }
}

bool Skipped(const LineMap& map) { return map.depth_m.empty(); }

void CheckMaps(const std::vector<LineMap>& maps) {
  for (size_t i = 0; i < maps.size(); ++i) {
    const LineMap& map = maps[i];
    if (Skipped(map)) continue;
    const std::string subject = "line map " + std::to_string(i) + " (" + map.camera.name + ")";
    CheckField(map.depth_m, CV_32FC1, map, subject, "depth_m");
    CheckField(map.direction, CV_32FC3, map, subject, "direction");
    CheckField(map.confidence, CV_32FC1, map, subject, "confidence");
  }
}

Tolerances TolerancesOf(const LineConsistencyOptions& options) {
  return {options.max_reprojection_px, options.max_relative_depth,
          std::cos(options.max_angle_deg * kPi / 180.0)};
}

std::vector<cv::Mat> KeptMasks(const LineConsistencyOptions& options,
                               const std::vector<LineMap>& maps, LineFusionSummary* summary) {
  const Tolerances tol = TolerancesOf(options);
  const int n = static_cast<int>(maps.size());
  std::vector<cv::Mat> kept(maps.size());
  if (summary != nullptr) *summary = LineFusionSummary{std::vector<LineViewSummary>(maps.size())};
  for (int i = 0; i < n; ++i) {
    const LineMap& map = maps[i];
    if (Skipped(map)) continue;
    kept[i] = cv::Mat(map.depth_m.size(), CV_8U, cv::Scalar(0));
    cv::Mat has_line(map.depth_m.size(), CV_8U, cv::Scalar(0));
    ParallelForEach(0, map.depth_m.rows, options.num_threads, Split::kBlocks, [&](int y) {
      for (int x = 0; x < map.depth_m.cols; ++x) {
        const std::optional<Line> line = LineAt(map, x, y);
        if (!line) continue;
        has_line.at<uchar>(y, x) = 1;
        int agreeing = 0;
        for (int j = 0; j < n && agreeing < options.min_agreeing_views; ++j) {
          if (j == i || Skipped(maps[j])) continue;
          if (Agreeing(tol, map, x, y, *line, maps[j])) ++agreeing;
        }
        if (agreeing >= options.min_agreeing_views) kept[i].at<uchar>(y, x) = 255;
      }
    });
    if (summary != nullptr) {
      LineViewSummary& view = summary->views[i];
      view.line_pixels = cv::countNonZero(has_line);
      view.kept_pixels = cv::countNonZero(kept[i]);
      view.rejected_pixels = view.line_pixels - view.kept_pixels;
    }
  }
  return kept;
}

// Sums over the pixels of one point.
struct PointSums {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();  // Σ t·tᵀ
  Eigen::Vector3d first_tangent = Eigen::Vector3d::Zero();
  double confidence = 0;
  int pixels = 0;
};

}  // namespace

void LineConsistencyOptions::Validate() const {
  const char* kName = "LineConsistencyOptions";
  RequireOption(max_reprojection_px > 0 && max_reprojection_px <= 10, kName, "max_reprojection_px",
                max_reprojection_px, "must be in (0, 10]");
  RequireOption(max_relative_depth > 0 && max_relative_depth <= 0.5, kName, "max_relative_depth",
                max_relative_depth, "must be in (0, 0.5]");
  RequireOption(max_angle_deg > 0 && max_angle_deg <= 90, kName, "max_angle_deg", max_angle_deg,
                "must be in (0, 90]");
  RequireOption(min_agreeing_views >= 1 && min_agreeing_views <= 16, kName, "min_agreeing_views",
                min_agreeing_views, "must be in [1, 16]");
  RequireOption(num_threads >= 1 && num_threads <= 64, kName, "num_threads", num_threads,
                "must be in [1, 64]");
}

std::vector<cv::Mat> CheckLineConsistency(const LineConsistencyOptions& options,
                                          const std::vector<LineMap>& maps,
                                          LineFusionSummary* summary) {
  options.Validate();
  CheckMaps(maps);
  return KeptMasks(options, maps, summary);
}

OrientedPoints FuseLineMaps(const LineConsistencyOptions& options, const std::vector<LineMap>& maps,
                            LineFusionSummary* summary) {
  options.Validate();
  CheckMaps(maps);
  LineFusionSummary local;
  if (summary == nullptr) summary = &local;
  const std::vector<cv::Mat> kept = KeptMasks(options, maps, summary);
  const Tolerances tol = TolerancesOf(options);
  const int n = static_cast<int>(maps.size());

  // point_of[i](y, x): the point pixel (x, y) of view i belongs to, -1 for none.
  std::vector<cv::Mat> point_of(maps.size());
  for (int i = 0; i < n; ++i) {
    if (!Skipped(maps[i])) point_of[i] = cv::Mat(maps[i].depth_m.size(), CV_32S, cv::Scalar(-1));
  }
  std::vector<int> start_view;
  for (int i = 0; i < n; ++i) {
    if (Skipped(maps[i])) continue;
    // Kept pixels no point holds start points, in raster order (serial: the numbering).
    for (int y = 0; y < kept[i].rows; ++y) {
      for (int x = 0; x < kept[i].cols; ++x) {
        if (kept[i].at<uchar>(y, x) == 0 || point_of[i].at<int>(y, x) >= 0) continue;
        point_of[i].at<int>(y, x) = static_cast<int>(start_view.size());
        start_view.push_back(i);
      }
    }
    // Later views' free kept pixels join the point of the pixel of view i they agree with.
    // Each worker reads point_of[i] and writes only its own rows of point_of[j].
    for (int j = i + 1; j < n; ++j) {
      if (Skipped(maps[j])) continue;
      ParallelForEach(0, kept[j].rows, options.num_threads, Split::kBlocks, [&](int y) {
        for (int x = 0; x < kept[j].cols; ++x) {
          if (kept[j].at<uchar>(y, x) == 0 || point_of[j].at<int>(y, x) >= 0) continue;
          const std::optional<Line> line = LineAt(maps[j], x, y);
          const std::optional<cv::Point> p = Agreeing(tol, maps[j], x, y, *line, maps[i]);
          if (p) point_of[j].at<int>(y, x) = point_of[i].at<int>(*p);
        }
      });
    }
  }

  // Sums in view order, then raster order: independent of the thread count.
  std::vector<PointSums> sums(start_view.size());
  for (int i = 0; i < n; ++i) {
    if (Skipped(maps[i])) continue;
    for (int y = 0; y < kept[i].rows; ++y) {
      for (int x = 0; x < kept[i].cols; ++x) {
        const int k = point_of[i].at<int>(y, x);
        if (k < 0) continue;
        const std::optional<Line> line = LineAt(maps[i], x, y);
        PointSums& s = sums[k];
        if (s.pixels == 0) s.first_tangent = line->tangent;
        s.position += line->point;
        s.scatter += line->tangent * line->tangent.transpose();
        s.confidence += maps[i].confidence.at<float>(y, x);
        ++s.pixels;
      }
    }
  }

  OrientedPoints points;
  points.positions.reserve(sums.size());
  points.directions.reserve(sums.size());
  points.confidence.reserve(sums.size());
  points.view.reserve(sums.size());
  for (size_t k = 0; k < sums.size(); ++k) {
    const PointSums& s = sums[k];
    Eigen::Vector3d direction = s.first_tangent;
    if (s.pixels > 1) {
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(s.scatter);
      direction = solver.eigenvectors().col(2).normalized();  // largest eigenvalue
      if (direction.dot(s.first_tangent) < 0) direction = -direction;
    }
    points.positions.push_back((s.position / s.pixels).cast<float>());
    points.directions.push_back(direction.cast<float>());
    points.confidence.push_back(static_cast<float>(s.confidence / s.pixels));
    points.view.push_back(start_view[k]);
    ++summary->views[start_view[k]].fused_points;
  }
  summary->points = points.size();
  return points;
}

}  // namespace hair4d
