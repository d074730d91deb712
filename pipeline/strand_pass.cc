#include "pipeline/strand_pass.h"

#include <nlohmann/json.hpp>

#include "core/io/rig_json.h"
#include "core/util/error.h"
#include "core/util/file_util.h"
#include "core/util/timer.h"
#include "pipeline/frame_range.h"
#include "pipeline/output_folder.h"
#include "pipeline/python_env.h"
#include "pipeline/run_journal.h"
#include "pipeline/strands_usd.h"

namespace hair4d {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

Rig RigOfOutput(const fs::path& out) {
  return ReadRigJson(CaptureOfOutput(out, "not an output folder of `hair4d run` or `reconstruct`") /
                     "rig.json");
}

std::vector<Eigen::Vector3f> TemplateAt(const OutputFolder& folder, int frame, bool* key_frame) {
  std::vector<Eigen::Vector3f> vertices;
  const fs::path path = folder.SequenceFramePath(frame);
  if (!fs::exists(path)) return vertices;
  const PolyData mesh = ReadPolyData(path);
  for (const auto& p : mesh.points) vertices.push_back(p.cast<float>());
  if (key_frame != nullptr) {
    for (const auto& [name, value] : mesh.field_values) {
      if (name == "key_frame") *key_frame = value != 0;
    }
  }
  return vertices;
}

}  // namespace

StrandPassReport RunStrandPass(const fs::path& out, const std::string& frames,
                               const PipelineOptions& pipeline_options,
                               const RunCallbacks& callbacks) {
  ValidateOptions(pipeline_options, PipelineKnobs::kStrands);
  const StrandTrackerOptions& options = pipeline_options.strand_tracker;
  const OutputFolder folder(out, RigOfOutput(out));
  const std::vector<int> point_frames = folder.PointFramesOnDisk();
  if (point_frames.empty()) {
    throw IoError(folder.PointsPvdPath().parent_path().string(),
                  "no oriented points (points/NNNNNN.vtp): run `hair4d run` or `hair4d "
                  "reconstruct` with 3D directions on (the default)");
  }
  const FrameRange range = ParseFrameRange(frames, point_frames.back() + 1);
  // The options the strand files depend on (not the USD switch or the thread count), so that
  // a resumed pass may change those.
  nlohmann::json journal_options = OptionsJson(pipeline_options, PipelineKnobs::kStrands);
  journal_options.erase("usd");
  journal_options.erase("threads");
  RunJournal journal(out, "strands", journal_options, "strands.json");
  fs::create_directories(folder.StrandsPvdPath().parent_path());

  StrandPassReport report;
  report.journal = journal.path();
  report.pvd = folder.StrandsPvdPath();
  std::optional<StrandSet> last;  // the strands of the last frame processed or read
  const auto has_points = [&](int f) {
    return std::binary_search(point_frames.begin(), point_frames.end(), f);
  };
  FrameLoop loop;
  loop.finished = [&](int f) {
    return !has_points(f) || journal.IsFinished(f, {folder.StrandsPath(f)});
  };
  loop.process = [&](int f) -> std::optional<json> {
    const Timer timer;
    // The previous frame's strands: in memory, or on disk after a resume.
    const StrandSet* previous = nullptr;
    if (last && last->frame == f - 1) {
      previous = &*last;
    } else if (f > range.first && fs::exists(folder.StrandsPath(f - 1))) {
      last = folder.ReadStrands(f - 1);
      previous = &*last;
    }
    bool key_frame = false;
    std::vector<Eigen::Vector3f> before, now = TemplateAt(folder, f, &key_frame);
    if (previous != nullptr) before = TemplateAt(folder, f - 1, nullptr);
    if (before.size() != now.size()) before.clear(), now.clear();
    const OrientedPoints points = folder.ReadPoints(f);
    StrandStepSummary step;
    StrandSet set = StepStrands(previous, f, f / folder.rig().frame_rate_hz, points, before, now,
                                key_frame, options, &step);
    folder.WriteStrands(set);
    folder.WriteStrandsPvd(folder.StrandFramesOnDisk());
    ++report.written;
    if (set.strands.empty()) ++report.empty_frames;
    json figures = {{"strands", step.strands},
                    {"active", step.active},
                    {"born", step.born},
                    {"retired", step.retired},
                    {"unsupported", step.unsupported},
                    {"forgotten", step.forgotten},
                    {"key_frame", step.key_frame},
                    {"supported_share", step.supported_share},
                    {"oriented_points", points.size()},
                    {"template", !now.empty()},
                    {"seconds", {{"strands", timer.ElapsedSeconds()}}}};
    last = std::move(set);
    return figures;
  };
  report.loop = RunFrameLoop(range, loop, &journal, callbacks);
  const std::vector<int> on_disk = folder.StrandFramesOnDisk();
  if (!on_disk.empty()) {
    if (!last || last->frame != on_disk.back()) last = folder.ReadStrands(on_disk.back());
    report.strands = static_cast<int>(last->strands.size());
    report.active = last->NumActive();
  }
  if (pipeline_options.strands_usd && !report.loop.stopped && !on_disk.empty()) {
    UsdExportOptions usd;
    usd.frame_rate_hz = folder.rig().frame_rate_hz;
    if (UsdExporterAvailable(usd)) {
      report.usd = ExportStrandsUsd(out, usd).usd;
    } else if (callbacks.warn) {
      try {
        RequirePythonModule(FindPython(usd.python), "pxr.Usd", "usd-core");
      } catch (const Error& e) {
        callbacks.warn(std::string("strands/strands.usd not written: ") + e.what());
      }
    }
  }
  return report;
}

}  // namespace hair4d
