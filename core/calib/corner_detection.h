// Finding the inner corners of a CalibrationBoard in images.
//
// Pixels follow OpenCV: (0, 0) is the centre of the top-left pixel, x right,
// y down. Corners come in the board's own order (calibration_board.h): OpenCV's
// detector returns the grid in an arbitrary one of its orientations, so the
// order is fixed here from the handedness of the grid and the colours of the
// outer squares (square (-1, -1) is black).
#pragma once

#include <Eigen/Core>
#include <map>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/calib/calibration_board.h"

namespace hair4d::calib {

struct CornerDetectionOptions {
  // true: cv::findChessboardCornersSB (sector-based; robust to blur and noise);
  // false: cv::findChessboardCorners (threshold and quads).
  bool sector_based = true;
  // Refine with cv::cornerSubPix after detection (needed for 0.1 px accuracy
  // on either detector).
  bool refine_with_corner_subpix = true;
  // Half side of the cornerSubPix search window, pixels, in [2, 30]. It is also
  // cut to a third of the smallest corner spacing seen in the image.
  int subpix_half_window_px = 5;
  // Smallest mean grey-level difference between the black and white outer
  // squares for the orientation to count as seen, in [1, 255].
  double min_contrast = 20.0;

  // Throws OptionsError naming the field, value and rule.
  void Validate() const;
};

// The board's inner corners in `image` (CV_8UC1 or CV_8UC3 BGR), in board
// order, or std::nullopt when the whole board is not found or its orientation
// cannot be told. No I/O.
std::optional<std::vector<Eigen::Vector2d>> DetectBoardCorners(
    const cv::Mat& image, const CalibrationBoard& board, const CornerDetectionOptions& options);

// What one camera saw of the board over a stream.
struct CameraDetections {
  std::string name;    // camera name, becomes the rig.json name
  std::string source;  // the stream (folder or video) the frames came from, for messages
  int width = 0;       // image size, pixels
  int height = 0;
  int frames_read = 0;  // frames looked at
  // Frame index -> the board's corners in that frame, board order; only frames
  // in which the whole board was found.
  std::map<int, std::vector<Eigen::Vector2d>> corners_px;
};

}  // namespace hair4d::calib
