// OUT/report/: one HTML page of an output folder, for a web browser (docs/FORMATS.md, "Run
// report page"). hair4d writes the pictures (a colour-mapped depth thumbnail of each
// reference view, the orientation preview and the error images of `hair4d eval`, for a few
// frames, downscaled to kReportThumbnailWidth_px) and their list, thumbnails.json; then
// scripts/run_report.py, run by the Python of python_env.h with matplotlib, reads run.json,
// track.json, strands.json and eval.json, draws the figures and writes the page. The page
// refers only to files in its own folder (no JavaScript, no network); every file is written
// under a temporary name, then renamed.
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "pipeline/sequence_runner.h"

namespace hair4d {

// Pictures wider than this are downscaled to it (aspect kept); narrower ones are kept.
constexpr int kReportThumbnailWidth_px = 320;

struct ReportOptions {
  std::filesystem::path html;  // the page; empty = OUT/report/index.html; pictures go beside it
  std::string python;          // interpreter with matplotlib; empty = FindPython's (python_env.h)
  int thumbnail_frames = 3;    // frames with pictures: first, last, evenly between; in [1, 100]

  // OptionsError naming the field unless each is in its range.
  void Validate() const;
};

// One picture of the page, as thumbnails.json lists it.
struct ReportThumbnail {
  std::string file;    // name in the page's folder, e.g. "depth_cam0_000000.png"
  std::string camera;  // camera name
  int frame = 0;
  std::string kind;              // "depth", "orientation" or "eval"
  std::string name;              // for "eval": what the image shows ("depth_error", "strands", ...)
  std::filesystem::path source;  // the file under OUT it was made from
  std::optional<double> depth_min_mm;  // for "depth": the colour map's range; none without
  std::optional<double> depth_max_mm;  // a valid pixel
};

struct ReportSummary {
  std::filesystem::path html;  // the page
  std::string python;          // the interpreter that drew the figures
  std::vector<int> frames;     // the frames with pictures
  std::vector<ReportThumbnail> thumbnails;
  bool evaluated = false;  // OUT/eval.json exists (the page has its accuracy section)
};

// `count` of `frames` (ascending, distinct): the first, the last and evenly spaced ones
// between them; all of them when there are no more than `count`.
std::vector<int> ChooseReportFrames(const std::vector<int>& frames, int count);

// A depth map (CV_32F metres, NaN or <= 0 invalid) as a CV_8UC3 picture: turbo colour map from
// the nearest valid depth (blue) to the farthest (red), invalid pixels black. Returns the
// range in metres through `min_m`, `max_m` (NaN when no pixel is valid: all black).
cv::Mat ColourDepthMap(const cv::Mat& depth_m, double* min_m, double* max_m);

// Writes the page of output folder `out` and its pictures. callbacks.info says what is read.
// Throws IoError naming OUT/run.json when it is missing (saying which commands write it), the
// Python when it does not run or lacks matplotlib (saying how to install it); FormatError
// naming run.json, track.json, strands.json or eval.json when one is not valid JSON, a depth
// map or picture that cannot be read, or the script when it fails.
ReportSummary WriteRunReport(const std::filesystem::path& out, const ReportOptions& options,
                             const RunCallbacks& callbacks = {});

}  // namespace hair4d
