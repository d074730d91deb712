// The planar checkerboard that calibration looks for, and its frame.
//
// Board frame (the same as data/synth's Checkerboard): metres; origin at the
// first inner corner; x along a row of inner corners, y along a column; z = 0
// is the printed plane, and the printed side is seen from the board's -z side,
// so in a frontal view board x and y run like image x and y. Inner corner
// (c, r) is at (c * square_m, r * square_m, 0) and has index r * inner_cols + c.
// The square diagonally outside corner 0 (square (-1, -1)) is black.
//
// One of inner_cols, inner_rows must be even and the other odd: only then does
// a half turn of the board change the colour of that corner square, so that the
// corner order can be told from the image in every view.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace hair4d::calib {

struct CalibrationBoard {
  int inner_cols = 9;       // inner corners along a row, >= 3
  int inner_rows = 6;       // inner corners along a column, >= 3; cols + rows odd
  double square_m = 0.025;  // side of one square, metres, > 0

  int CornerCount() const { return inner_cols * inner_rows; }
  // All inner corners in the board frame, index r * inner_cols + c.
  std::vector<Eigen::Vector3d> CornersInBoard() const;
  // Centre of the corner grid, board frame.
  Eigen::Vector3d Centre() const {
    return {0.5 * (inner_cols - 1) * square_m, 0.5 * (inner_rows - 1) * square_m, 0.0};
  }

  // Throws OptionsError naming the field ("board.inner_cols", ...), its value
  // and the rule.
  void Validate() const;
};

}  // namespace hair4d::calib
