#include "pipeline/commands.h"

#include <memory>
#include <optional>

#include "core/io/rig_json.h"
#include "core/util/error.h"
#include "core/util/file_util.h"
#include "core/util/timer.h"
#include "pipeline/frame_pipeline.h"
#include "pipeline/head_pass.h"
#include "pipeline/head_pose_file.h"
#include "pipeline/output_folder.h"
#include "pipeline/sequence_pipeline.h"
#include "pipeline/template_file.h"

namespace hair4d {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

void Warn(const RunCallbacks& callbacks, RunJournal* journal, const std::string& text,
          RunReport* report) {
  journal->AddWarning(text);
  if (callbacks.warn) callbacks.warn(text);
  ++report->warnings;
}

// Reads frame `f`, reconstructs it from *state (read back from OUT when it is not frame
// f − 1's, e.g. on resume), writes its outputs and makes *state frame f's.
FrameResult ReconstructFrame(int f, CaptureReader* capture, FramePipeline* pipeline,
                             const OutputFolder& folder, FrameState* state) {
  Timer read_timer;
  FrameSet set = capture->Read(f);
  if (pipeline->Propagates(f) && state->frame != f - 1) {
    *state =
        folder.ReadState(*pipeline, f - 1, [capture](int g) { return capture->Read(g).images; });
  }
  const double read_s = read_timer.ElapsedSeconds();
  FrameResult result = pipeline->Process(std::move(set), *state);
  json& seconds = result.figures["seconds"];
  seconds["read"] = read_s;
  seconds["write"] = folder.WriteFrame(*pipeline, result);
  double total = 0;
  for (auto it = seconds.begin(); it != seconds.end(); ++it) total += it->get<double>();
  seconds["total"] = total;
  *state = pipeline->NextState(result);
  return result;
}

// The sequence pipeline with the state an earlier run left in OUT, if any.
std::unique_ptr<SequencePipeline> OpenSequence(const OutputFolder& folder,
                                               const PipelineOptions& options, FrameReader reader) {
  auto sequence = std::make_unique<SequencePipeline>(options.TrackWithThreads(), folder.rig(),
                                                     std::move(reader));
  if (const std::optional<std::string> bytes = folder.ReadSequenceState()) {
    sequence->LoadState(*bytes, folder.SequenceStatePath().string());
  }
  // Without the head stage, the head pose comes from OUT/head/: --head-prior needs it; the
  // head anchor (on by default) uses it where it exists.
  // --head-poses FILE replaces both.
  const bool given_poses = !options.head_pose_file.empty();
  const fs::path head_pose_path =
      given_poses ? fs::path(options.head_pose_file) : folder.path() / "head" / "head_pose.json";
  if (given_poses || (!options.track.head_pose && (options.track.tracker.head_prior ||
                                                   (options.track.tracker.head_anchor_weight > 0 &&
                                                    fs::exists(head_pose_path))))) {
    const fs::path& path = head_pose_path;
    if (!fs::exists(path)) {
      throw IoError(path.string(),
                    given_poses ? "is missing (--head-poses)"
                                : "is missing: --head-prior needs the head pose; run `hair4d "
                                  "head --out " +
                                      folder.path().string() + "` first");
    }
    auto poses = std::make_shared<HeadPoseFile>(ReadHeadPoseFile(path));
    sequence->SetHeadPoses([poses](int frame) -> std::optional<Eigen::Isometry3d> {
      const HeadPoseRecord* record = poses->Find(frame);
      return record != nullptr ? record->pose : std::nullopt;
    });
  }
  if (!options.template_file.empty() && !sequence->registered()) {
    const fs::path path = options.template_file;
    const TemplateFile file = ReadTemplateFile(path);
    try {
      sequence->StartFrom(file.mesh, file.frame);
    } catch (const OptionsError& e) {
      throw FormatError(path.string(), e.what());
    }
  }
  return sequence;
}

// Writes the frames the step released, the .pvd and then the resume state, so that a kill
// at any point leaves a state whose frames are all written.
void WriteSequence(const OutputFolder& folder, const SequencePipeline& sequence,
                   const std::vector<SequenceFrame>& released) {
  for (const SequenceFrame& f : released) folder.WriteSequenceFrame(f.frame, f.mesh);
  if (!sequence.released_frames().empty()) folder.WritePvd(sequence.released_frames());
  folder.WriteSequenceState(sequence.SaveState());
}

// After the frame loop: the frames the filter still holds, unless the run was stopped (then
// they stay in the state, to resume as a killed run does), and the report's sequence part.
void FinishSequence(const OutputFolder& folder, SequencePipeline* sequence,
                    const RunJournal& journal, RunReport* report) {
  if (!report->loop.stopped) WriteSequence(folder, *sequence, sequence->Finish());
  report->key_frames = sequence->key_frames();
  report->journal = journal.path();
  report->pvd = folder.PvdPath();
}

// Tracks frame `f`, writes what it releases; returns the step's figures with its seconds.
json TrackFrame(int f, const std::vector<DepthMap>& depths, const PolyData& mesh,
                const FrameSet* frames, const OutputFolder& folder, SequencePipeline* sequence) {
  Timer timer;
  SequencePipeline::Step step = sequence->Process(f, depths, mesh, frames);
  if (step.head && sequence->head_proxy() != nullptr) {
    WriteHeadFrame(folder.path(), *sequence->head_proxy(), *step.head, folder.rig().frame_rate_hz);
  }
  WriteSequence(folder, *sequence, step.released);
  step.figures["seconds"] = timer.ElapsedSeconds();
  return step.figures;
}

// The options run.json / track.json record: the knobs, and the template file when one is given
// (its digest too, so that a resume or a merge tells two templates apart).
json JournalOptions(const PipelineOptions& options, PipelineKnobs knobs) {
  json out = OptionsJson(options, knobs);
  if (!options.template_file.empty()) {
    ReadTemplateFile(options.template_file);  // a clear error before any work
    out["template"] = {{"file", fs::absolute(options.template_file).string()},
                       {"digest", FileDigest(options.template_file)}};
  }
  if (!options.head_pose_file.empty()) {
    ReadHeadPoseFile(options.head_pose_file);  // a clear error before any work
    out["head_poses"] = {{"file", fs::absolute(options.head_pose_file).string()},
                         {"digest", FileDigest(options.head_pose_file)}};
  }
  return out;
}

json CaptureOptions(const PipelineOptions& options, PipelineKnobs knobs, const fs::path& capture) {
  json out = JournalOptions(options, knobs);
  out["capture"] = fs::absolute(capture).string();
  return out;
}

}  // namespace

RunReport Reconstruct(const fs::path& capture_dir, const fs::path& out, const std::string& frames,
                      const PipelineOptions& options, const RunCallbacks& callbacks) {
  ValidateOptions(options, PipelineKnobs::kReconstruct);
  CaptureReader capture = CaptureReader::Open(capture_dir);
  const FrameRange range = ParseFrameRange(frames, capture.frame_count());
  FramePipeline pipeline(capture.rig(), options.ReconstructWithThreads());
  const OutputFolder folder(out, capture.rig());
  RunJournal journal(out, "reconstruct",
                     CaptureOptions(options, PipelineKnobs::kReconstruct, capture_dir));
  if (callbacks.info) callbacks.info(capture.Describe());

  RunReport report;
  FrameState state;
  FrameLoop loop;
  loop.finished = [&](int f) { return journal.IsFinished(f, folder.FrameOutputs(pipeline, f)); };
  loop.process = [&](int f) -> std::optional<json> {
    FrameResult result = ReconstructFrame(f, &capture, &pipeline, folder, &state);
    for (const std::string& w : result.warnings) Warn(callbacks, &journal, w, &report);
    ++report.reconstructed;
    return result.figures;
  };
  report.loop = RunFrameLoop(range, loop, &journal, callbacks);
  report.journal = journal.path();
  return report;
}

RunReport Track(const fs::path& recon, const std::string& frames, const PipelineOptions& options,
                const RunCallbacks& callbacks) {
  ValidateOptions(options, PipelineKnobs::kTrack);
  const fs::path run_path = recon / "run.json";
  const fs::path capture_dir =
      CaptureOfOutput(recon, "not a reconstruction folder (run `hair4d reconstruct` first)");
  json run = json::parse(ReadFile(run_path));
  const OutputFolder folder(recon, ReadRigJson(capture_dir / "rig.json"));
  int frame_count = 0;
  for (auto it = run["frames"].begin(); it != run["frames"].end(); ++it) {
    frame_count = std::max(frame_count, std::stoi(it.key()) + 1);
  }
  if (frame_count == 0) throw IoError(run_path.string(), "records no reconstructed frame");
  const FrameRange range = ParseFrameRange(frames, frame_count);
  const std::vector<int> references = folder.ReferencesOnDisk();
  if (references.empty()) {
    throw IoError((recon / "depth").string(), "holds no depth maps of rig cameras");
  }

  RunReport report;
  RunJournal journal(recon, "track", JournalOptions(options, PipelineKnobs::kTrack), "track.json");
  // Image tracks need the capture's images; without them the fit uses the depth only.
  std::optional<CaptureReader> capture;
  if (options.track.image_tracks) {
    try {
      capture = CaptureReader::Open(capture_dir);
    } catch (const Error& e) {
      Warn(callbacks, &journal, std::string("no image tracks: ") + e.what(), &report);
    }
  }
  FrameReader reader;
  if (capture) reader = [&capture](int f) { return capture->Read(f); };
  std::unique_ptr<SequencePipeline> sequence = OpenSequence(folder, options, reader);

  FrameLoop loop;
  loop.finished = [&](int f) { return sequence->last_frame() && f <= *sequence->last_frame(); };
  loop.process = [&](int f) -> std::optional<json> {
    if (!run["frames"].contains(std::to_string(f))) {
      journal.AddWarning("frame " + std::to_string(f) + ": not reconstructed, skipped");
      return std::nullopt;
    }
    json figures = TrackFrame(f, folder.ReadDepthMaps(references, f), folder.ReadMesh(f), nullptr,
                              folder, sequence.get());
    const double seconds = figures["seconds"].get<double>();
    figures["seconds"] = {{"track", seconds}};
    ++report.tracked;
    return figures;
  };
  report.loop = RunFrameLoop(range, loop, &journal, callbacks);
  FinishSequence(folder, sequence.get(), journal, &report);
  return report;
}

TemplateReport WriteTemplate(const fs::path& capture_dir, int frame, const fs::path& file,
                             const PipelineOptions& options, const RunCallbacks& callbacks) {
  ValidateOptions(options, PipelineKnobs::kRun);
  Timer timer;
  CaptureReader capture = CaptureReader::Open(capture_dir);
  if (frame < 0 || frame >= capture.frame_count()) {
    throw OptionsError("--frame", std::to_string(frame) + " is outside the capture's frames 0:" +
                                      std::to_string(capture.frame_count()));
  }
  if (callbacks.info) callbacks.info(capture.Describe());
  FramePipeline pipeline(capture.rig(), options.ReconstructWithThreads());
  FrameResult result = pipeline.Process(capture.Read(frame), FrameState{});
  const SequencePipeline sequence(options.TrackWithThreads(), capture.rig(), nullptr);
  const TemplateMesh mesh = sequence.BuildTemplateFor(result.depth, result.mesh);
  if (mesh.vertices.empty()) {
    throw IoError((capture_dir / capture.rig().cameras[pipeline.references()[0]].name /
                   FrameFileName(frame, ""))
                      .string(),
                  "no hair surface in this frame to build a template on; choose another --frame");
  }
  WriteTemplateFile(file, mesh, frame);
  TemplateReport report;
  report.frame = frame;
  report.vertices = static_cast<int>(mesh.vertices.size());
  report.triangles = static_cast<int>(mesh.triangles.size());
  report.seconds = timer.ElapsedSeconds();
  return report;
}

RunReport Run(const fs::path& capture_dir, const fs::path& out, const std::string& frames,
              const PipelineOptions& options, const RunCallbacks& callbacks) {
  ValidateOptions(options, PipelineKnobs::kRun);
  CaptureReader capture = CaptureReader::Open(capture_dir);
  const FrameRange range = ParseFrameRange(frames, capture.frame_count());
  FramePipeline pipeline(capture.rig(), options.ReconstructWithThreads());
  const OutputFolder folder(out, capture.rig());
  RunJournal journal(out, "run", CaptureOptions(options, PipelineKnobs::kRun, capture_dir));
  std::unique_ptr<SequencePipeline> sequence =
      OpenSequence(folder, options, [&capture](int f) { return capture.Read(f); });
  if (callbacks.info) callbacks.info(capture.Describe());

  RunReport report;
  FrameState state;
  auto tracked = [&](int f) { return sequence->last_frame() && f <= *sequence->last_frame(); };
  auto reconstructed = [&](int f) {
    return journal.IsFinished(f, folder.FrameOutputs(pipeline, f));
  };
  FrameLoop loop;
  loop.finished = [&](int f) { return tracked(f) && reconstructed(f); };
  loop.process = [&](int f) -> std::optional<json> {
    json figures;
    std::vector<DepthMap> depths;
    PolyData mesh;
    FrameSet images;  // empty when read back: the sequence pipeline reads them itself
    if (reconstructed(f)) {
      // Reconstructed before a kill, not yet tracked: read it back.
      figures = journal.root()["frames"][std::to_string(f)];
      depths = folder.ReadDepthMaps(pipeline.references(), f);
      mesh = folder.ReadMesh(f);
    } else {
      FrameResult result = ReconstructFrame(f, &capture, &pipeline, folder, &state);
      for (const std::string& w : result.warnings) Warn(callbacks, &journal, w, &report);
      figures = std::move(result.figures);
      depths = std::move(result.depth);
      mesh = std::move(result.mesh);
      images = std::move(result.frames);
      ++report.reconstructed;
    }
    if (!tracked(f)) {
      json track = TrackFrame(f, depths, mesh, images.images.empty() ? nullptr : &images, folder,
                              sequence.get());
      figures["seconds"]["track"] = track["seconds"];
      track.erase("seconds");
      figures["track"] = std::move(track);
      ++report.tracked;
    }
    return figures;
  };
  report.loop = RunFrameLoop(range, loop, &journal, callbacks);
  FinishSequence(folder, sequence.get(), journal, &report);
  if (options.strands && options.reconstruct.directions && !report.loop.stopped) {
    if (callbacks.info) callbacks.info("strands: tracing and carrying hair strands");
    report.strand_pass = RunStrandPass(out, frames, options, callbacks);
    report.strands = true;
    report.loop.stopped = report.strand_pass.loop.stopped;
  }
  return report;
}

}  // namespace hair4d
