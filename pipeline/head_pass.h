// The head stage over an output folder (temporal/head_tracker.h), frame by frame:
//   the capture's images and masks + OUT/depth/<cam>/NNNNNN.exr (the anchors)
//   → OUT/head/head_pose.json, head/head_NNNNNN.vtp, head/head.pvd (head_pose_file.h),
//     OUT/head.json (journal)
// `hair4d head` runs it alone. The tracker's state after each frame goes to
// head/state_<frame parity>.bin (the frame number inside), so a pass killed anywhere
// resumes from the state of the frame before its first unfinished one, to the same files
// as a pass that never stopped.
#pragma once

#include <filesystem>
#include <string>

#include "pipeline/options.h"
#include "pipeline/sequence_runner.h"
#include "temporal/head_tracker.h"

namespace hair4d {

struct HeadPassReport {
  FrameLoopSummary loop;
  int with_pose = 0;                // frames written now with a pose
  int without_pose = 0;             // frames written now where no view saw the head
  int anchors = 0;                  // frames written now that (re)took the appearance samples
  double seconds_per_frame = 0.0;   // head tracking alone, mean over the frames written now
  std::filesystem::path pose_file;  // OUT/head/head_pose.json
  std::filesystem::path pvd;        // OUT/head/head.pvd
};

// Writes frame step.frame's head files: head/head_NNNNNN.vtp (removed when it has no pose),
// its record in head/head_pose.json (read, updated, rewritten) and head/head.pvd.
void WriteHeadFrame(const std::filesystem::path& out, const HeadProxy& proxy, const HeadStep& step,
                    double frame_rate_hz);

// Where a head pass gets its capture and its first surface: by default an output folder's
// run.json and depth maps. With `template_file`: the capture `capture` and a tracking
// template (template_file.h), whose vertices at its frame are the appearance samples'
// surface; the pass then starts at the template's frame and needs no depth (it never
// re-anchors). That is a take's head track before its chunks run (workflow/Snakefile): every
// chunk's `run --template T --head-poses` gets poses of the one track.
struct HeadPassInput {
  std::filesystem::path capture;        // with template_file; else run.json's
  std::filesystem::path template_file;  // empty: OUT/depth/
};

// `out` is a folder `hair4d run` or `reconstruct` wrote (its run.json names the capture), or
// any folder with input.template_file; `frames` "A:B" or empty = every frame with depth maps
// (from the template's frame to the last with a template). Throws IoError naming OUT/depth
// when there are none, OptionsError when a template's pass would not start at its frame.
HeadPassReport RunHeadPass(const std::filesystem::path& out, const std::string& frames,
                           const PipelineOptions& options, const RunCallbacks& callbacks,
                           const HeadPassInput& input = {});

}  // namespace hair4d
