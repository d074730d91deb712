// Joins the output folders of runs over chunks of one take (`hair4d run --frames A:B
// --template T`, one per chunk, e.g. in parallel on a cluster: workflow/Snakefile) into one
// output folder, as one `hair4d run` over the whole take would have written it, so that
// `hair4d strands`, `eval`, `report` and ParaView read it as they read any other:
//   - every per-frame file of every chunk (depth/, direction/, points/, meshes/, sequence/,
//     ...) hard-linked under the same name (copied when the folders are on different file
//     systems);
//   - sequence/hair.pvd and points/points.pvd listing every frame in order;
//   - with overlap_frames W: each later chunk starts W frames before the previous one ends,
//     and over those W frames the tracked meshes are blended from the earlier chunk's into
//     the later one's (weights (k+1)/(W+1), k = 0..W−1), so the seam between two chunks,
//     whose templates were registered apart, is spread over W+1 frame steps instead of one
//     jump; every other per-frame file of those frames is the earlier chunk's;
//   - the velocity of the seam's frames (the blended ones and the later chunk's first own
//     frame) measured from the merged meshes (a chunk cannot know it);
//   - OUT/run.json: "command": "merge", the chunks' common options, every frame's figures,
//     "chunks": [{"folder", "first_frame", "end_frame"}] (half-open, in frame order; a later
//     chunk's range includes its W overlap frames), "overlap_frames", the
//     chunks' seconds summed, the largest peak memory, their warnings.
// Checked first, each refusal naming the folders: every chunk is a finished `run` (its
// tracked frames are its recorded frames, with no gap); the chunks ran on the same capture
// with the same options and the same template file (a chunk without --template builds its
// own, with other ids); their frames join with no gap and no overlap but the W frames of
// overlap_frames, each chunk longer than W, from the capture's
// first frame to its last unless `allow_partial`; the tracked meshes share vertex count,
// triangles and ids. A merge rerun over the same chunks rewrites the same folder.
#pragma once

#include <filesystem>
#include <vector>

#include "pipeline/sequence_runner.h"

namespace hair4d {

struct MergeOptions {
  bool allow_partial = false;  // accept chunks covering only part of the capture's frames
  int overlap_frames = 0;      // frames each later chunk shares with the one before; >= 0
};

struct MergeReport {
  int chunks = 0;
  int first_frame = 0;
  int end_frame = 0;  // half-open
  int linked_files = 0;
  int copied_files = 0;  // where a hard link was not possible
  std::filesystem::path pvd;
  std::filesystem::path journal;
};

// Throws IoError (a chunk folder or its run.json missing), FormatError (a chunk that is not a
// finished run), MismatchError (chunks that do not belong together, gaps, overlaps), each
// naming the folders.
MergeReport MergeChunks(const std::vector<std::filesystem::path>& chunks,
                        const std::filesystem::path& out, const MergeOptions& options,
                        const RunCallbacks& callbacks);

}  // namespace hair4d
