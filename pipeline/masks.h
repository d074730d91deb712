// `hair4d masks` as a library call: hair masks for a capture that has none, from a clean
// background plate per camera (core/masks/plate_mask.h, the compute), written in the
// capture's mask layout <out>/<camera>/<frame:06d>.png (255 = hair; by default
// <capture>/masks, where reconstruct and run read them) and, when asked, scored against
// ground-truth masks with the tri-state measure of core/masks/mask_eval.h.
//
// Plates: <plates>/<camera>.png (or .jpg), one colour frame of the empty rig per camera, of
// rig.json's size. Masks already in <out> are kept unless `force`. Masks written into the
// capture's own mask folder are estimated for every frame first and written at the end,
// since the capture reader reads that folder; such a run must cover every frame.
// The report (masks.json, docs/FORMATS.md "hair masks") is built here and written by
// WriteMasksReport, after the caller has shown the figures.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/masks/mask_eval.h"
#include "core/masks/plate_mask.h"
#include "pipeline/frame_range.h"
#include "pipeline/sequence_runner.h"

namespace hair4d {

struct MasksRequest {
  std::filesystem::path capture;  // rig.json + one stream per camera
  std::filesystem::path plates;   // background plates; empty = <capture>/plates
  std::filesystem::path out;      // mask folder to write; empty = <capture>/masks
  std::string frames;             // range "A:B" (frame_range.h); empty = all
  bool force = false;             // overwrite masks already in `out`
  bool eval = false;              // score the masks against ground truth
  // Ground-truth masks <truth>/<camera>/<frame:06d>.png for `eval`; empty =
  // <capture>/groundtruth/masks, else <capture>/masks when `out` is elsewhere.
  std::filesystem::path truth;
  std::filesystem::path json_path;  // the report; empty = <out>/masks.json
  PlateMaskOptions plate;
  MaskEvalOptions eval_options;
};

// The scores of `eval`, summed over the frames.
struct MasksEvaluation {
  std::filesystem::path truth;         // the ground-truth folder used
  std::vector<MaskScores> per_camera;  // rig order
  MaskScores total;                    // every camera and frame
};

struct MasksReport {
  std::filesystem::path out;            // the mask folder written
  std::filesystem::path json_path;      // where WriteMasksReport writes `json`
  FrameRange range;                     // frames written
  std::vector<std::string> cameras;     // rig order
  std::optional<MasksEvaluation> eval;  // when asked for
  nlohmann::json json;                  // the report masks.json holds
  double seconds = 0.0;                 // wall-clock time of MakeMasks
};

// Estimates and writes the masks. `callbacks.info` gets the capture's description before
// the first frame; `callbacks.progress(done, total, frame)` is called once with done = 0
// before the first frame (so the caller's clock starts with the work) and after each
// frame; `stop` and `warn` are not used. Throws OptionsError for bad options (naming
// --frames for a range that does not cover the capture's mask folder), IoError naming the
// file or folder (a missing plate, masks already in `out` without `force`, missing ground
// truth), MismatchError naming the file (a plate or ground-truth mask of the wrong size).
MasksReport MakeMasks(const MasksRequest& request, const RunCallbacks& callbacks);

// Writes report.json to report.json_path atomically (creating its folder). Throws IoError
// naming the path.
void WriteMasksReport(const MasksReport& report);

}  // namespace hair4d
