// Scores a reconstruction folder against a synthetic capture's ground truth, in
// millimetres (docs/FORMATS.md, "eval.json"):
//   per reference view and frame: accuracy (distance from each reconstructed point to the
//   nearest true strand: median, p90, share within 2 mm), completeness (share of true
//   hair points within 2 / 5 mm of the reconstruction), per-pixel depth error, beside the
//   same for a 5×5 median of the true depth; the orientation error when OUT/orientation/
//   exists, beside the true field averaged over 5×5 pixels;
//   the tracked sequence (OUT/sequence/hair.pvd): constant topology, displacement error
//   after the first segment, jitter beside the truth's and the independent per-frame
//   meshes', mesh accuracy, depth flicker.
// Reads files, writes nothing: the caller stores the report.
#pragma once

#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

namespace hair4d {

struct EvalRequest {
  std::filesystem::path capture;  // with groundtruth/
  std::filesystem::path out;      // the reconstruction
  std::string reference;          // camera to score; empty = every camera with depth maps
  std::string frames;             // range "A:B"; empty = all
  int accuracy_every = 10;        // sequence mesh accuracy on every n-th frame (and the last); >= 1
};

// The report eval.json holds: "references": {cam: {"summary", "frames"}}, "sequence".
// `progress(label, done, total)` after each scored frame (may be empty). Throws IoError /
// FormatError / MismatchError naming the file, OptionsError naming --reference.
nlohmann::json ScoreReconstruction(
    const EvalRequest& request,
    const std::function<void(const std::string& label, int done, int total)>& progress = {});

}  // namespace hair4d
