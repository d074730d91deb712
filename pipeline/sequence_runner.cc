#include "pipeline/sequence_runner.h"

#include "core/util/timer.h"

namespace hair4d {

FrameLoopSummary RunFrameLoop(const FrameRange& range, const FrameLoop& loop, RunJournal* journal,
                              const RunCallbacks& callbacks) {
  FrameLoopSummary summary;
  summary.frames = range.size();
  Timer timer;
  int done = 0;
  for (int f = range.first; f < range.last; ++f) {
    if (callbacks.stop && callbacks.stop()) {
      summary.stopped = true;
      break;
    }
    if (loop.finished && loop.finished(f)) {
      ++summary.skipped;
    } else {
      const std::optional<nlohmann::json> figures = loop.process(f);
      ++summary.processed;
      if (figures) journal->RecordFrame(f, *figures);
    }
    if (callbacks.progress) callbacks.progress(++done, summary.frames, f);
  }
  journal->Save();
  summary.seconds = timer.ElapsedSeconds();
  return summary;
}

}  // namespace hair4d
