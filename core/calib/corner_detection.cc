#include "core/calib/corner_detection.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "core/util/error.h"

namespace hair4d::calib {
namespace {

// Grid order: index r * cols + c of a cols x rows grid mapped through one of
// the four symmetries of a non-square grid.
std::vector<Eigen::Vector2d> Reordered(const std::vector<Eigen::Vector2d>& corners, int cols,
                                       int rows, bool flip_c, bool flip_r) {
  std::vector<Eigen::Vector2d> out(corners.size());
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const int sc = flip_c ? cols - 1 - c : c;
      const int sr = flip_r ? rows - 1 - r : r;
      out[r * cols + c] = corners[sr * cols + sc];
    }
  }
  return out;
}

// Signed area of the outer quadrilateral; positive when grid x and y run like
// image x and y (the printed side seen from the front).
double SignedOuterArea(const std::vector<Eigen::Vector2d>& g, int cols, int rows) {
  const std::array<Eigen::Vector2d, 4> q = {g[0], g[cols - 1], g[rows * cols - 1],
                                            g[(rows - 1) * cols]};
  double area = 0;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector2d& a = q[i];
    const Eigen::Vector2d& b = q[(i + 1) % 4];
    area += a.x() * b.y() - b.x() * a.y();
  }
  return 0.5 * area;
}

double Bilinear(const cv::Mat& gray, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= gray.cols || y0 + 1 >= gray.rows) return NAN;
  const double ax = x - x0, ay = y - y0;
  auto at = [&](int yy, int xx) { return static_cast<double>(gray.at<uint8_t>(yy, xx)); };
  return (1 - ay) * ((1 - ax) * at(y0, x0) + ax * at(y0, x0 + 1)) +
         ay * ((1 - ax) * at(y0 + 1, x0) + ax * at(y0 + 1, x0 + 1));
}

// Mean grey level of white minus black outer squares, with the colours that
// grid order `g` implies (square (i, j) black when i + j is even). Samples the
// middle of each square of the outer ring through the grid's homography.
double OuterRingContrast(const cv::Mat& gray, const std::vector<Eigen::Vector2d>& g, int cols,
                         int rows) {
  std::vector<cv::Point2f> grid_pts, image_pts;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      grid_pts.emplace_back(static_cast<float>(c), static_cast<float>(r));
      image_pts.emplace_back(static_cast<float>(g[r * cols + c].x()),
                             static_cast<float>(g[r * cols + c].y()));
    }
  }
  const cv::Mat h = cv::findHomography(grid_pts, image_pts, 0);
  if (h.empty()) return 0.0;
  double black_sum = 0, white_sum = 0;
  int black_n = 0, white_n = 0;
  auto sample_square = [&](int i, int j) {
    const bool black = ((i + j) % 2 + 2) % 2 == 0;
    for (double du : {-0.2, 0.0, 0.2}) {
      for (double dv : {-0.2, 0.0, 0.2}) {
        const double u = i + 0.5 + du, v = j + 0.5 + dv;
        const double w = h.at<double>(2, 0) * u + h.at<double>(2, 1) * v + h.at<double>(2, 2);
        const double x = (h.at<double>(0, 0) * u + h.at<double>(0, 1) * v + h.at<double>(0, 2)) / w;
        const double y = (h.at<double>(1, 0) * u + h.at<double>(1, 1) * v + h.at<double>(1, 2)) / w;
        const double value = Bilinear(gray, x, y);
        if (std::isnan(value)) continue;
        if (black) {
          black_sum += value;
          ++black_n;
        } else {
          white_sum += value;
          ++white_n;
        }
      }
    }
  };
  for (int i = -1; i < cols; ++i) {
    sample_square(i, -1);
    sample_square(i, rows - 1);
  }
  for (int j = 0; j < rows - 1; ++j) {
    sample_square(-1, j);
    sample_square(cols - 1, j);
  }
  if (black_n == 0 || white_n == 0) return 0.0;
  return white_sum / white_n - black_sum / black_n;
}

}  // namespace

void CornerDetectionOptions::Validate() const {
  if (subpix_half_window_px < 2 || subpix_half_window_px > 30) {
    throw OptionsError("corner_detection.subpix_half_window_px",
                       std::to_string(subpix_half_window_px) + " px; must be in [2, 30]");
  }
  if (!(min_contrast >= 1.0 && min_contrast <= 255.0)) {
    throw OptionsError("corner_detection.min_contrast",
                       std::to_string(min_contrast) + " grey levels; must be in [1, 255]");
  }
}

std::optional<std::vector<Eigen::Vector2d>> DetectBoardCorners(
    const cv::Mat& image, const CalibrationBoard& board, const CornerDetectionOptions& options) {
  assert(image.type() == CV_8UC1 || image.type() == CV_8UC3);
  cv::Mat gray;
  if (image.channels() == 3) {
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  } else {
    gray = image;
  }
  const int cols = board.inner_cols, rows = board.inner_rows;
  const cv::Size pattern(cols, rows);
  std::vector<cv::Point2f> found;
  bool ok = false;
  if (options.sector_based) {
    ok = cv::findChessboardCornersSB(gray, pattern, found, cv::CALIB_CB_NORMALIZE_IMAGE);
  } else {
    ok = cv::findChessboardCorners(gray, pattern, found,
                                   cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
  }
  if (!ok || static_cast<int>(found.size()) != board.CornerCount()) return std::nullopt;

  if (options.refine_with_corner_subpix) {
    // Keep the window inside one square: a third of the smallest spacing.
    double min_spacing = std::numeric_limits<double>::infinity();
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < cols; ++c) {
        const cv::Point2f p = found[r * cols + c];
        if (c + 1 < cols)
          min_spacing = std::min(min_spacing, cv::norm(found[r * cols + c + 1] - p));
        if (r + 1 < rows)
          min_spacing = std::min(min_spacing, cv::norm(found[(r + 1) * cols + c] - p));
      }
    }
    const int half =
        std::max(2, std::min(options.subpix_half_window_px, static_cast<int>(min_spacing / 3.0)));
    cv::cornerSubPix(gray, found, cv::Size(half, half), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4));
  }

  std::vector<Eigen::Vector2d> corners;
  corners.reserve(found.size());
  for (const cv::Point2f& p : found) corners.emplace_back(p.x, p.y);

  // Of the four grid symmetries, two have the right handedness; the colours of
  // the outer squares pick one of them.
  std::optional<std::vector<Eigen::Vector2d>> best;
  double best_contrast = -std::numeric_limits<double>::infinity();
  for (bool flip_c : {false, true}) {
    for (bool flip_r : {false, true}) {
      std::vector<Eigen::Vector2d> g = Reordered(corners, cols, rows, flip_c, flip_r);
      if (SignedOuterArea(g, cols, rows) <= 0) continue;
      const double contrast = OuterRingContrast(gray, g, cols, rows);
      if (contrast > best_contrast) {
        best_contrast = contrast;
        best = std::move(g);
      }
    }
  }
  if (!best || best_contrast < options.min_contrast) return std::nullopt;
  return best;
}

}  // namespace hair4d::calib
