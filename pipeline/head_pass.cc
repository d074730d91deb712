#include "pipeline/head_pass.h"

#include <cmath>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "core/io/capture_reader.h"
#include "core/util/error.h"
#include "core/util/file_util.h"
#include "core/util/timer.h"
#include "pipeline/frame_range.h"
#include "pipeline/head_pose_file.h"
#include "pipeline/output_folder.h"
#include "pipeline/run_journal.h"
#include "pipeline/template_file.h"
#include "temporal/state_codec.h"

namespace hair4d {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

fs::path StatePath(const fs::path& out, int frame) {
  return out / "head" / ("state_" + std::to_string(frame % 2) + ".bin");
}

// The tracker state saved after `frame`, or nullopt when neither state file holds it.
std::optional<std::string> ReadStateAfter(const fs::path& out, int frame) {
  const fs::path path = StatePath(out, frame);
  if (!fs::exists(path)) return std::nullopt;
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  internal::StateReader reader(bytes, path.string());
  if (reader.Get<int32_t>() != frame) return std::nullopt;
  return bytes.substr(sizeof(int32_t));
}

void WriteStateAfter(const fs::path& out, int frame, const std::string& state) {
  internal::StateWriter writer;
  writer.Put<int32_t>(frame);
  WriteFileAtomically(StatePath(out, frame), writer.bytes() + state);
}

fs::path MeshPath(const fs::path& out, int frame) {
  return out / "head" / ("head_" + FrameFileName(frame, ".vtp"));
}

void WritePoses(const fs::path& out, const HeadPoseFile& poses) {
  WriteHeadPoseFile(out / "head" / "head_pose.json", poses);
  std::vector<PvdEntry> entries;
  for (const HeadPoseRecord& r : poses.frames) {
    if (r.pose) entries.push_back({r.time_s, MeshPath(out, r.frame).filename().string()});
  }
  WritePvd(out / "head" / "head.pvd", entries);
}

void WriteStepMesh(const fs::path& out, const HeadProxy& proxy, const HeadStep& step, double rate) {
  if (step.pose) {
    WritePolyData(MeshPath(out, step.frame),
                  HeadProxyMesh(proxy, *step.pose, step.frame, step.frame / rate));
  } else {
    fs::remove(MeshPath(out, step.frame));
  }
}

}  // namespace

void WriteHeadFrame(const fs::path& out, const HeadProxy& proxy, const HeadStep& step,
                    double frame_rate_hz) {
  fs::create_directories(out / "head");
  const fs::path path = out / "head" / "head_pose.json";
  HeadPoseFile poses;
  if (fs::exists(path)) poses = ReadHeadPoseFile(path);
  poses.frame_rate_hz = frame_rate_hz;
  poses.proxy = proxy;
  WriteStepMesh(out, proxy, step, frame_rate_hz);
  poses.Put(RecordOfStep(step, frame_rate_hz));
  WritePoses(out, poses);
}

HeadPassReport RunHeadPass(const fs::path& out, const std::string& frames,
                           const PipelineOptions& pipeline_options, const RunCallbacks& callbacks,
                           const HeadPassInput& input) {
  ValidateOptions(pipeline_options, PipelineKnobs::kHead);
  HeadTrackerOptions options = pipeline_options.track.head;
  options.num_threads = pipeline_options.num_threads;
  const bool from_template = !input.template_file.empty();
  if (from_template && input.capture.empty()) {
    throw OptionsError("--capture", "is needed with --template (the capture to track)");
  }
  std::optional<TemplateFile> given;
  if (from_template) given = ReadTemplateFile(input.template_file);
  const fs::path capture_dir =
      from_template ? input.capture
                    : CaptureOfOutput(out, "not an output folder of `hair4d run` or `reconstruct`");
  CaptureReader capture = CaptureReader::Open(capture_dir);
  const OutputFolder folder(out, capture.rig());
  const std::vector<int> references =
      from_template ? std::vector<int>{} : folder.ReferencesOnDisk();
  if (!from_template && references.empty()) {
    throw IoError((out / "depth").string(),
                  "no depth maps (depth/<cam>/NNNNNN.exr): run `hair4d run` or `hair4d "
                  "reconstruct` first, or give --capture and --template");
  }
  const FrameRange range = ParseFrameRange(
      frames.empty() && given ? std::to_string(given->frame) + ":" : frames, capture.frame_count());
  if (given && range.first != given->frame) {
    throw OptionsError("--frames", frames + " must start at the template's frame " +
                                       std::to_string(given->frame) + " (" +
                                       input.template_file.string() + ")");
  }
  // The options the poses depend on (not the thread count), and a template's source.
  json journal_options = OptionsJson(pipeline_options, PipelineKnobs::kHead);
  journal_options.erase("threads");
  if (given) {
    journal_options["capture"] = fs::absolute(capture_dir).string();
    journal_options["template"] = {{"file", fs::absolute(input.template_file).string()},
                                   {"digest", FileDigest(input.template_file)}};
  }
  RunJournal journal(out, "head", journal_options, "head.json");
  fs::create_directories(out / "head");
  const double rate = capture.rig().frame_rate_hz;

  HeadPassReport report;
  report.pose_file = out / "head" / "head_pose.json";
  report.pvd = out / "head" / "head.pvd";
  HeadPoseFile poses;
  poses.frame_rate_hz = rate;
  if (fs::exists(report.pose_file)) poses = ReadHeadPoseFile(report.pose_file);
  std::vector<Camera> cameras = capture.rig().cameras;
  std::optional<HeadTracker> tracker;
  std::optional<int> tracker_frame;  // the last frame the tracker has seen
  const auto mesh_path = [&](int f) { return MeshPath(out, f); };
  double tracking_seconds = 0.0;

  FrameLoop loop;
  loop.finished = [&](int f) {
    const HeadPoseRecord* record = poses.Find(f);
    return record != nullptr && journal.IsFinished(f, {report.pose_file}) &&
           (!record->pose || fs::exists(mesh_path(f)));
  };
  loop.process = [&](int f) -> std::optional<json> {
    if (!tracker || tracker_frame != f - 1) {
      tracker.emplace(options, cameras);
      tracker_frame.reset();
      if (f > range.first) {
        const std::optional<std::string> state = ReadStateAfter(out, f - 1);
        if (!state) {
          throw IoError(StatePath(out, f - 1).string(),
                        "holds no head tracker state after frame " + std::to_string(f - 1) +
                            ": delete OUT/head and OUT/head.json to start the head pass again");
        }
        tracker->LoadState(*state, StatePath(out, f - 1).string());
      }
    }
    const FrameSet set = capture.Read(f);
    HeadFrame frame;
    frame.frame = f;
    for (const cv::Mat& image : set.images) {
      cv::Mat grey;
      cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
      frame.grey.push_back(grey);
    }
    frame.masks = set.masks;
    std::vector<DepthMap> depths;
    bool has_depth = !from_template;
    for (int r : references) has_depth = has_depth && fs::exists(folder.DepthPath(r, f));
    if (has_depth) depths = folder.ReadDepthMaps(references, f);
    frame.depths = has_depth ? &depths : nullptr;
    if (given && f == given->frame) frame.points = &given->mesh.vertices;
    const Timer timer;
    const HeadStep step = tracker->Track(frame);
    const double seconds = timer.ElapsedSeconds();
    tracking_seconds += seconds;
    tracker_frame = f;
    if (!tracker->started() && given) {
      throw IoError(input.template_file.string(),
                    "gives the head tracker too few surface points seen by the cameras at frame " +
                        std::to_string(f));
    }
    if (!tracker->started()) {
      throw IoError(folder.DepthPath(references.front(), f).string(),
                    "gives no surface to anchor the head tracker on (no depth at frame " +
                        std::to_string(f) + ")");
    }
    poses.proxy = tracker->proxy();
    const HeadPoseRecord record = RecordOfStep(step, rate);
    WriteStepMesh(out, poses.proxy, step, rate);
    if (step.pose) {
      ++report.with_pose;
    } else {
      ++report.without_pose;
      if (callbacks.warn) {
        callbacks.warn("frame " + std::to_string(f) +
                       ": no view sees the head (every mask is "
                       "empty); no pose");
      }
    }
    if (step.anchored) ++report.anchors;
    poses.Put(record);
    WriteStateAfter(out, f, tracker->SaveState());
    WritePoses(out, poses);
    json figures{{"pose", step.pose.has_value()},   {"ess", step.ess_share},
                 {"confidence", step.confidence},   {"views_used", step.views_used},
                 {"views_empty", step.views_empty}, {"anchored", step.anchored},
                 {"seconds", {{"head", seconds}}}};
    if (std::isfinite(step.fill_share)) {
      figures["fill_share"] = step.fill_share;
      figures["sphere_centre"] = step.sphere_centre;
    }
    return figures;
  };
  report.loop = RunFrameLoop(range, loop, &journal, callbacks);
  const int written = report.with_pose + report.without_pose;
  report.seconds_per_frame = written > 0 ? tracking_seconds / written : 0.0;
  return report;
}

}  // namespace hair4d
