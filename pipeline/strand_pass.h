// The strand stage over an output folder (temporal/strand_tracker.h), frame by frame:
//   OUT/points/NNNNNN.vtp (required) + OUT/sequence/hair_NNNNNN.vtp (when tracked)
//   → OUT/strands/strands_NNNNNN.vtp, OUT/strands/strands.pvd, OUT/strands.json (journal)
// `hair4d strands` runs it alone; `hair4d run` runs it after its frame loop. Each frame
// reads only files (the previous frame's strands and the template at both frames, float32
// as written), so a killed pass resumes, from the files on disk, to the same files as one
// that never stopped. A frame with no oriented points gives an empty strand set, counted.
// A pass that was not stopped ends by writing OUT/strands/strands.usd (strands_usd.h) when
// options.strands_usd is on and the USD library is installed; else callbacks.warn says how
// to install it.
#pragma once

#include <filesystem>
#include <string>

#include "pipeline/options.h"
#include "pipeline/sequence_runner.h"

namespace hair4d {

struct StrandPassReport {
  FrameLoopSummary loop;
  int written = 0;                // frames written now
  int empty_frames = 0;           // of those, frames with no strand
  int strands = 0;                // strands (active and inactive) at the last frame
  int active = 0;                 // active strands at the last frame
  std::filesystem::path journal;  // OUT/strands.json
  std::filesystem::path pvd;      // OUT/strands/strands.pvd
  std::filesystem::path usd;      // OUT/strands/strands.usd when written, else empty
};

// `out` is a folder `hair4d run` or `hair4d reconstruct` wrote (its run.json names the
// capture, whose rig.json gives the frame rate); `frames` "A:B" or empty = every frame with
// oriented points; options.strand_tracker is used. Throws IoError naming OUT/points when there are
// no oriented points.
StrandPassReport RunStrandPass(const std::filesystem::path& out, const std::string& frames,
                               const PipelineOptions& options, const RunCallbacks& callbacks);

}  // namespace hair4d
