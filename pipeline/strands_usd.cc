#include "pipeline/strands_usd.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "core/io/rig_json.h"
#include "core/util/error.h"
#include "core/util/file_util.h"
#include "core/util/subprocess.h"
#include "pipeline/output_folder.h"
#include "pipeline/python_env.h"

namespace hair4d {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr char kUsdModule[] = "pxr.UsdGeom";
constexpr char kUsdPackage[] = "usd-core";

fs::path ExporterScript() { return SourcePath("scripts/strands_usd.py"); }

void AppendFloat32(float value, std::string* bytes) {
  uint32_t bits;
  std::memcpy(&bits, &value, sizeof(bits));
  for (int shift = 0; shift < 32; shift += 8) bytes->push_back(static_cast<char>(bits >> shift));
}

std::string Number(double value) {
  std::ostringstream text;
  text.precision(17);
  text << value;
  return text.str();
}

// The frame rate of the capture that OUT/run.json names.
double RunFrameRate(const fs::path& out) {
  const fs::path capture =
      CaptureOfOutput(out,
                      "missing, and the frame rate comes from the capture it names; pass the rate "
                      "(--frame-rate-hz)");
  return ReadRigJson(capture / "rig.json").frame_rate_hz;
}

// Keeps each strand's point count and the frame it was first seen in; FormatError naming
// the file, the frame and the strand when a count changes.
class PointCountCheck {
 public:
  void Add(const StrandSet& set, const fs::path& path) {
    for (const Strand& strand : set.strands) {
      const int count = static_cast<int>(strand.points.size());
      const auto [it, first] = seen_.try_emplace(strand.id, Seen{count, set.frame});
      if (!first && it->second.count != count) {
        throw FormatError(path.string(),
                          "frame " + std::to_string(set.frame) + ": strand " +
                              std::to_string(strand.id) + " has " + std::to_string(count) +
                              " points, but " + std::to_string(it->second.count) + " in frame " +
                              std::to_string(it->second.frame) +
                              " (a strand keeps its point count through the sequence)");
      }
    }
  }
  int strands() const { return static_cast<int>(seen_.size()); }

 private:
  struct Seen {
    int count;
    int frame;
  };
  std::map<int, Seen> seen_;
};

std::vector<std::string> ExporterCommand(const std::string& python, const fs::path& usd,
                                         const UsdExportOptions& options) {
  return {python, ExporterScript().string(), "--out", usd.string(), "--width-m",
          Number(options.width_m),
          // One argument with "=": argparse would take a separate "-y" for an option.
          options.world_up == WorldUp::kPlusY ? "--world-up=+y" : "--world-up=-y"};
}

// The frames of OUT/strands/; IoError naming the folder when it is missing or holds none.
std::vector<int> StrandFrames(const OutputFolder& folder) {
  const fs::path dir = folder.StrandsUsdPath().parent_path();
  if (!fs::is_directory(dir)) {
    throw IoError(dir.string(),
                  "missing: there are no strands to export (strands_NNNNNN.vtp files)");
  }
  std::vector<int> frames = folder.StrandFramesOnDisk();
  if (frames.empty()) throw IoError(dir.string(), "holds no strands_NNNNNN.vtp files");
  return frames;
}

// Writes the strands stream of `frames` to `input`, each frame read from its file and checked
// by `counts`; stops early when the exporter closed its input (its error then says why).
void StreamFrames(const OutputFolder& folder, const std::vector<int>& frames, double frame_rate_hz,
                  const RunCallbacks& callbacks, PointCountCheck* counts, ProcessInput& input) {
  const int total = static_cast<int>(frames.size());
  if (!input.Write(StrandsStreamHeader(frame_rate_hz, total))) return;
  for (int k = 0; k < total; ++k) {
    const StrandSet set = folder.ReadStrands(frames[k]);
    counts->Add(set, folder.StrandsPath(frames[k]));
    if (!input.Write(StrandsStreamFrame(set))) return;
    if (callbacks.progress) callbacks.progress(k + 1, total, frames[k]);
  }
}

// Runs the exporter with its stdin from `feed`, writing `usd` under a temporary name and then
// renaming it; returns what it printed. On failure the temporary file is removed and an
// earlier `usd` stays; FormatError naming the script with its error when it fails.
std::string RunExporter(const std::string& python, const fs::path& usd,
                        const UsdExportOptions& options,
                        const std::function<void(ProcessInput&)>& feed) {
  const fs::path tmp = TemporarySibling(usd);
  try {
    const ProcessResult result = RunProcess(ExporterCommand(python, tmp, options), feed);
    if (result.exit_code != 0) {
      throw FormatError(ExporterScript().string(), ScriptFailure(result));
    }
    if (!fs::exists(tmp)) throw IoError(usd.string(), "the exporter wrote no file");
    std::error_code ec;
    fs::rename(tmp, usd, ec);
    if (ec) throw IoError(usd.string(), "cannot rename temporary file: " + ec.message());
    return result.output;
  } catch (...) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw;
  }
}

}  // namespace

void UsdExportOptions::Validate() const {
  RequireOption(frame_rate_hz == 0 || (std::isfinite(frame_rate_hz) && frame_rate_hz > 0),
                "UsdExportOptions", "frame_rate_hz", frame_rate_hz, "> 0, or 0 for the rig's");
  RequireOption(width_m > 0 && width_m <= 0.01, "UsdExportOptions", "width_m", width_m,
                "in (0, 0.01] metres");
}

std::string StrandsStreamHeader(double frame_rate_hz, int frames) {
  const json header = {{"format", "hair4d-strands"},
                       {"version", 1},
                       {"frame_rate_hz", frame_rate_hz},
                       {"frames", frames}};
  return header.dump() + "\n";
}

std::string StrandsStreamFrame(const StrandSet& set) {
  json ids = json::array(), active = json::array(), counts = json::array();
  size_t points = 0;
  for (const Strand& strand : set.strands) {
    ids.push_back(strand.id);
    active.push_back(strand.active ? 1 : 0);
    counts.push_back(strand.points.size());
    points += strand.points.size();
  }
  const json line = {{"frame", set.frame},
                     {"time_s", set.time_s},
                     {"ids", ids},
                     {"active", active},
                     {"counts", counts}};
  std::string bytes = line.dump() + "\n";
  bytes.reserve(bytes.size() + 12 * points);
  for (const Strand& strand : set.strands) {
    for (const Eigen::Vector3f& p : strand.points) {
      for (int c = 0; c < 3; ++c) AppendFloat32(p[c], &bytes);
    }
  }
  return bytes;
}

bool UsdExporterAvailable(const UsdExportOptions& options) {
  return fs::exists(ExporterScript()) && PythonHasModule(FindPython(options.python), kUsdModule);
}

UsdExportReport ExportStrandsUsd(const fs::path& out, const UsdExportOptions& options,
                                 const RunCallbacks& callbacks) {
  options.Validate();
  const OutputFolder folder(out, Rig{});  // for its strands paths and readers, which need no rig
  const std::vector<int> frames = StrandFrames(folder);
  UsdExportReport report;
  report.usd = folder.StrandsUsdPath();
  report.frame_rate_hz = options.frame_rate_hz > 0 ? options.frame_rate_hz : RunFrameRate(out);
  report.python = FindPython(options.python);
  RequirePythonModule(report.python, kUsdModule, kUsdPackage);
  if (!fs::exists(ExporterScript())) throw IoError(ExporterScript().string(), "missing");
  EnsureWritableDirectory(report.usd.parent_path());
  if (callbacks.info) {
    callbacks.info("export-usd: " + std::to_string(frames.size()) + " frames of " +
                   report.usd.parent_path().string() + " to " + ExporterScript().string() + " (" +
                   report.python + ")");
  }
  PointCountCheck counts;
  const std::string printed =
      RunExporter(report.python, report.usd, options, [&](ProcessInput& input) {
        StreamFrames(folder, frames, report.frame_rate_hz, callbacks, &counts, input);
      });
  if (callbacks.warn && !printed.empty()) callbacks.warn(printed);
  report.frames = static_cast<int>(frames.size());
  report.strands = counts.strands();
  return report;
}

}  // namespace hair4d
