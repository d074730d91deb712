#include "core/calib/calibration_board.h"

#include <cmath>
#include <string>

#include "core/util/error.h"

namespace hair4d::calib {

std::vector<Eigen::Vector3d> CalibrationBoard::CornersInBoard() const {
  std::vector<Eigen::Vector3d> corners;
  corners.reserve(CornerCount());
  for (int r = 0; r < inner_rows; ++r) {
    for (int c = 0; c < inner_cols; ++c) corners.emplace_back(c * square_m, r * square_m, 0.0);
  }
  return corners;
}

void CalibrationBoard::Validate() const {
  if (inner_cols < 3) {
    throw OptionsError("board.inner_cols",
                       std::to_string(inner_cols) + " inner corners; must be at least 3");
  }
  if (inner_rows < 3) {
    throw OptionsError("board.inner_rows",
                       std::to_string(inner_rows) + " inner corners; must be at least 3");
  }
  if ((inner_cols + inner_rows) % 2 == 0) {
    throw OptionsError("board.inner_cols/inner_rows",
                       std::to_string(inner_cols) + "x" + std::to_string(inner_rows) +
                           " inner corners; one count must be even and the other odd, or the "
                           "board looks the same after a half turn");
  }
  if (!(square_m > 0.0) || !std::isfinite(square_m)) {
    throw OptionsError("board.square_m",
                       std::to_string(square_m) + " m; must be a finite length > 0");
  }
}

}  // namespace hair4d::calib
