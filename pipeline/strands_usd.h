// strands/strands.usd: every strands/strands_NNNNNN.vtp of an output folder in one USD stage
// (docs/FORMATS.md), for Blender and other USD readers. Pixar's USD library is Python here
// (usd-core, pinned in scripts/requirements.txt): hair4d reads the frames with OutputFolder
// and pipes them, as the strands stream (docs/FORMATS.md), to scripts/strands_usd.py run by
// the Python of python_env.h, which writes the stage under a temporary name; hair4d then
// renames it into place. The stage holds one linear BasisCurves prim with every strand id
// of the sequence (constant topology), points time-sampled once per frame, time code = frame
// number, metres, upAxis Y.
#pragma once

#include <filesystem>
#include <string>

#include "core/strands/strand_set.h"
#include "pipeline/sequence_runner.h"

namespace hair4d {

// Which world axis points up.
enum class WorldUp {
  kPlusY,   // the synthetic head frame (data/synth/head.h): y up, the face looks along +z
  kMinusY,  // a calibrated rig's world, its first camera's frame (OpenCV: y down)
};

struct UsdExportOptions {
  std::string python;        // interpreter with usd-core; empty = FindPython's (python_env.h)
  double frame_rate_hz = 0;  // time codes per second, > 0; 0 = rig.json's of OUT/run.json's capture
  double width_m = 1e-4;     // drawn strand width, metres, (0, 0.01]
  WorldUp world_up = WorldUp::kPlusY;  // +y: as is; -y: the stage's root turned 180° about x

  // OptionsError naming the field unless each is in its range.
  void Validate() const;
};

struct UsdExportReport {
  std::filesystem::path usd;  // OUT/strands/strands.usd
  std::string python;         // the interpreter that wrote it
  int frames = 0;             // time samples: one per strands file
  int strands = 0;            // curves: every strand id of the sequence
  double frame_rate_hz = 0;
};

// Writes OUT/strands/strands.usd from every strands file on disk; callbacks.progress after
// each frame is streamed, callbacks.warn for what the exporter printed on success. Throws
// IoError naming OUT/strands when it holds no strands files, OUT/run.json when the frame
// rate must come from it and it is missing, the Python when it lacks pxr (saying how to
// install it); FormatError naming a strands file that is bad or whose strand changed its
// point count (with the frame and the id), or naming the script when it fails.
UsdExportReport ExportStrandsUsd(const std::filesystem::path& out, const UsdExportOptions& options,
                                 const RunCallbacks& callbacks = {});

// True when the exporter can run: its script exists and options.python (or FindPython's
// choice) imports pxr. For a run that writes strands.usd at its end only when it can.
bool UsdExporterAvailable(const UsdExportOptions& options = {});

// The strands stream (docs/FORMATS.md): its header line, and one frame (a JSON line, then the
// points as float32 little-endian x, y, z, strand after strand).
std::string StrandsStreamHeader(double frame_rate_hz, int frames);
std::string StrandsStreamFrame(const StrandSet& set);

}  // namespace hair4d
