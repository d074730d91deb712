// Scores a reconstruction folder against a synthetic capture's ground truth, in
// millimetres (docs/FORMATS.md, "eval.json"):
//   per reference view and frame: accuracy (distance from each reconstructed point to the
//   nearest true strand: median, p90, share within 2 mm = precision), completeness (share
//   of true hair points within 2 / 5 mm of the reconstruction), F-score at 2 mm, per-pixel
//   depth error, beside the same for a 5×5 median of the true depth; the orientation error
//   when OUT/orientation/ exists, beside the true field averaged over 5×5 pixels; the 3D
//   direction error when OUT/direction/ exists;
//   the fused oriented points (OUT/points/): accuracy, precision, completeness over the
//   true hair points of every camera, F-score, direction error;
//   error images of the reference views (depth error, direction error), to be written by
//   WriteEvalImages;
//   the tracked sequence (OUT/sequence/hair.pvd): constant topology, displacement error
//   after the first segment, jitter beside the truth's and the independent per-frame
//   meshes', mesh accuracy, depth flicker.
//   the hair strands (OUT/strands/, core/eval/strand_eval.h), per frame: strand counts and
//   lengths, precision and recall at 2 mm and 20°, over the true strands' visible length;
//   over time: displacement error and jitter of the strand points beside the truth's, point
//   counts kept by ids; a picture of the strands over each camera's input image.
// ScoreReconstruction reads files and writes nothing: the caller stores the report.
#pragma once

#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/io/vtk_polydata.h"

namespace hair4d {

struct EvalRequest {
  std::filesystem::path capture;  // with groundtruth/
  std::filesystem::path out;      // the reconstruction
  std::string reference;          // camera to score; empty = every camera with depth maps
  std::string frames;             // range "A:B"; empty = all
  int accuracy_every = 10;        // sequence mesh accuracy on every n-th frame (and the last); >= 1
  bool error_images_every_frame = false;  // error images of every scored frame, not the first
  // Only the tracked sequence (OUT/sequence/hair.pvd): no depth maps, points or images.
  bool sequence_only = false;
  bool score_strands = true;  // score OUT/strands/ when it exists (not with sequence_only)
};

// A false-colour error map of one reference view and frame (core/eval/error_image.h).
struct EvalImage {
  std::string camera;
  int frame = 0;
  std::string name;  // "depth_error" (0-10 mm), "direction_error" (0-90 deg) or "strands"
  cv::Mat image;     // CV_8UC3
};

struct EvalResult {
  // What eval.json holds: "references": {cam: {"summary", "frames"}}, "fused_points",
  // "strands", "sequence".
  nlohmann::json report;
  std::vector<EvalImage> images;
  // With a tracked sequence: the last scored frame of its first segment, with point data
  // displacement_error_mm, displacement_error and true_displacement (m, since the first
  // frame) and truth_distance_mm (the vertex to the true point it follows, first frame).
  std::optional<PolyData> displacement_mesh;
};

// `progress(label, done, total)` after each scored frame (may be empty). Throws IoError /
// FormatError / MismatchError naming the file, OptionsError naming --reference.
EvalResult ScoreReconstruction(
    const EvalRequest& request,
    const std::function<void(const std::string& label, int done, int total)>& progress = {});

// Where WriteEvalImages puts `image`: dir/<camera>/<frame:06d>_<name>.png.
std::filesystem::path EvalImagePath(const std::filesystem::path& dir, const EvalImage& image);
// Writes every image as a PNG at its EvalImagePath, atomically.
void WriteEvalImages(const std::filesystem::path& dir, const std::vector<EvalImage>& images);

}  // namespace hair4d
