// False-colour pictures of per-pixel error maps, for the PNGs `hair4d eval` writes
// (docs/FORMATS.md, "eval.json"): errors from 0 to a full-scale value through OpenCV's
// turbo colour map (blue = 0, red = full scale and above), pixels without a value dark
// grey, and on the right a legend bar with its scale in text. Compute only; no file I/O.
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace hair4d {

// Width in pixels of the legend panel right of the map.
constexpr int kErrorLegendWidth_px = 64;

// `error`: CV_32F, NaN = not scored. `full_scale` (> 0): the value shown red, in the
// unit `unit` names (e.g. "mm", "deg"). Returns CV_8UC3 (BGR), error.cols +
// kErrorLegendWidth_px wide, error.rows high.
cv::Mat RenderErrorImage(const cv::Mat& error, double full_scale, const std::string& unit);

}  // namespace hair4d
