// The one frame loop of `reconstruct`, `track` and `run`: over a frame range, skip the
// frames an earlier run finished, process the others in order, record each in the run's
// journal (run_journal.h) as soon as its outputs are written, report progress after
// every frame, and check between frames whether to stop (a stopped run resumes later
// exactly as a killed one does).
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "pipeline/frame_range.h"
#include "pipeline/run_journal.h"

namespace hair4d {

// How a run talks to its caller; every member may be empty.
struct RunCallbacks {
  std::function<void(int done, int total, int frame)> progress;  // after each frame
  std::function<bool()> stop;                                    // true: stop before the next frame
  std::function<void(const std::string&)> info;                  // what is being read
  std::function<void(const std::string&)> warn;                  // expected trouble
};

// The work of one command, frame by frame.
struct FrameLoop {
  std::function<bool(int frame)> finished;  // done by an earlier run: skip
  // Processes the frame and writes its outputs; returns its figures for the journal, or
  // nullopt when there is nothing to record (e.g. a frame the input does not have).
  std::function<std::optional<nlohmann::json>(int frame)> process;
};

struct FrameLoopSummary {
  int frames = 0;     // in the range
  int processed = 0;  // processed now (recorded or not)
  int skipped = 0;    // finished by an earlier run
  bool stopped = false;
  double seconds = 0.0;  // wall-clock time of the loop
};

FrameLoopSummary RunFrameLoop(const FrameRange& range, const FrameLoop& loop, RunJournal* journal,
                              const RunCallbacks& callbacks);

}  // namespace hair4d
