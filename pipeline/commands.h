// hair4d's three streaming commands as library calls: each opens its inputs, runs the
// frame loop (sequence_runner.h) with the frame and/or sequence pipeline, writes OUT
// (output_folder.h) and its journal, and resumes what an earlier run left unfinished.
//   Reconstruct:  capture → depth/, meshes/, ... and OUT/run.json
//   Track:        a reconstruction folder → sequence/ and RECON/track.json
//   Run:          capture → both, frame by frame, in one pass; then the strands
//                 (strand_pass.h) unless options.strands is off
//   WriteTemplate: one frame of a capture → the template file a run starting there builds
//                 (template_file.h), for runs over chunks of one take (options.template_file)
// `frames` is a range "A:B" (frame_range.h); empty = all. Errors are hair4d::Error
// naming the file or option; expected trouble (no hair in a frame, no images for the
// image tracks) goes to callbacks.warn and the journal's warnings.
#pragma once

#include <filesystem>
#include <string>

#include "pipeline/options.h"
#include "pipeline/sequence_runner.h"
#include "pipeline/strand_pass.h"

namespace hair4d {

struct RunReport {
  FrameLoopSummary loop;
  int reconstructed = 0;          // frames reconstructed now
  int tracked = 0;                // frames tracked now
  int warnings = 0;               // warnings of this run
  int key_frames = 0;             // of the tracked sequence
  std::filesystem::path journal;  // run.json or track.json
  std::filesystem::path pvd;      // sequence/hair.pvd (track and run)
  bool strands = false;           // run: the strand pass ran (strand_pass.h)
  StrandPassReport strand_pass;
};

RunReport Reconstruct(const std::filesystem::path& capture, const std::filesystem::path& out,
                      const std::string& frames, const PipelineOptions& options,
                      const RunCallbacks& callbacks);

// `recon` is a folder that `Reconstruct` wrote; its run.json names the capture, whose
// images give the image tracks (without them, the fit uses the depth only).
RunReport Track(const std::filesystem::path& recon, const std::string& frames,
                const PipelineOptions& options, const RunCallbacks& callbacks);

struct TemplateReport {
  int frame = 0;
  int vertices = 0;
  int triangles = 0;
  double seconds = 0.0;
};
// Reconstructs `frame` of the capture cold (as the first frame of a run) with `options` and
// writes the template a run starting there would build to `file`. OptionsError naming
// --frame outside the capture; IoError naming the capture's frame when it has no hair
// surface to build a template on.
TemplateReport WriteTemplate(const std::filesystem::path& capture, int frame,
                             const std::filesystem::path& file, const PipelineOptions& options,
                             const RunCallbacks& callbacks);

RunReport Run(const std::filesystem::path& capture, const std::filesystem::path& out,
              const std::string& frames, const PipelineOptions& options,
              const RunCallbacks& callbacks);

}  // namespace hair4d
