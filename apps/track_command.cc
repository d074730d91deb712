#include "apps/track_command.h"

#include <cstdio>
#include <memory>

#include "apps/frame_range.h"
#include "apps/run_journal.h"
#include "apps/stereo_cli.h"
#include "apps/track_cli.h"
#include "core/io/rig_json.h"
#include "core/util/error.h"
#include "core/util/file_util.h"
#include "core/util/progress.h"
#include "core/util/timer.h"

namespace hair4d::apps {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

void PrintSequenceSummary(const fs::path& out, const SequenceWriter& writer) {
  std::printf("  sequence     %s/sequence/hair_NNNNNN.vtp (one template: same vertices and triangles"
              " in every frame)\n",
              out.c_str());
  std::printf("  time series  %s  (ParaView: File > Open, then Play)\n", writer.PvdPath().c_str());
  std::printf("  key-frames   %d (frame 0 and re-registrations; field data 'key_frame')\n",
              writer.key_frames());
}

// ---- hair4d track -----------------------------------------------------------

struct TrackCommandArgs {
  std::string recon;
  std::string frames;
  bool quiet = false;
  TrackArgs track;
};

int RunTrack(const TrackCommandArgs& args) {
  const fs::path recon(args.recon);
  const fs::path report = recon / "run.json";
  if (!fs::exists(report)) {
    throw IoError(report.string(), "not a reconstruction folder (run `hair4d reconstruct` first)");
  }
  json run;
  try {
    run = json::parse(ReadFile(report));
  } catch (const json::parse_error&) {
    throw FormatError(report.string(), "malformed JSON");
  }
  const std::string capture = run["options"].value("capture", "");
  if (capture.empty()) throw FormatError(report.string(), "names no capture folder");
  const Rig rig = ReadRigJson(fs::path(capture) / "rig.json");

  int frame_count = 0;
  for (auto it = run["frames"].begin(); it != run["frames"].end(); ++it) {
    frame_count = std::max(frame_count, std::stoi(it.key()) + 1);
  }
  if (frame_count == 0) throw IoError(report.string(), "records no reconstructed frame");
  const FrameRange range = ParseFrameRange(args.frames, frame_count);
  std::vector<int> references;
  for (size_t i = 0; i < rig.cameras.size(); ++i) {
    if (fs::is_directory(recon / "depth" / rig.cameras[i].name)) references.push_back(static_cast<int>(i));
  }
  if (references.empty()) throw IoError((recon / "depth").string(), "holds no depth maps of rig cameras");

  RunJournal journal(recon, "track", {{"track", TrackArgsJson(args.track)}}, "track.json");
  // Image tracks need the capture's images; without them the fit uses the depth only.
  std::optional<CaptureReader> images;
  if (args.track.image_tracks) {
    try {
      images = CaptureReader::Open(capture);
    } catch (const Error& e) {
      const std::string w = std::string("no image tracks: ") + e.what();
      journal.AddWarning(w);
      Warn(w);
    }
  }
  SequenceWriter writer(recon, rig.frame_rate_hz, args.track, images ? &*images : nullptr);
  Progress progress("track", range.size(), args.quiet);
  Timer timer;
  int done = 0, tracked = 0;
  for (int f = range.first; f < range.last; ++f, progress.Update(++done, "frame " + std::to_string(f))) {
    if (writer.last_tracked_frame() && f <= *writer.last_tracked_frame()) continue;
    if (!run["frames"].contains(std::to_string(f))) {
      journal.AddWarning("frame " + std::to_string(f) + ": not reconstructed, skipped");
      continue;
    }
    std::vector<DepthMap> depths;
    for (int r : references) {
      depths.push_back(ReadDepthMapForCamera(
          recon / "depth" / rig.cameras[r].name / FrameFileName(f, ".exr"), rig.cameras[r]));
    }
    const PolyData mesh = ReadPolyData(recon / "meshes" / FrameFileName(f, ".vtp"));
    Timer frame_timer;
    json figures = writer.Process(f, depths, mesh);
    figures["seconds"] = {{"track", frame_timer.ElapsedSeconds()}};
    journal.RecordFrame(f, figures);
    ++tracked;
  }
  writer.Finish();
  progress.Finish();
  journal.Save();
  std::printf("track: %d frames tracked", tracked);
  if (tracked > 0) std::printf(", %.2f s per frame", timer.ElapsedSeconds() / tracked);
  std::printf(", peak memory %.0f MB\n", PeakResidentBytes() / 1e6);
  PrintSequenceSummary(recon, writer);
  std::printf("  report       %s\n", journal.path().c_str());
  return 0;
}

// ---- hair4d run -------------------------------------------------------------

struct RunCommandArgs {
  std::string capture;
  std::string out;
  std::string frames;
  bool quiet = false;
  StereoArgs stereo;
  TrackArgs track;
};

int RunAll(const RunCommandArgs& args) {
  CaptureReader capture = CaptureReader::Open(args.capture);
  const FrameRange range = ParseFrameRange(args.frames, capture.frame_count());
  ReconstructionWriter recon(&capture, args.out, args.stereo);
  json options = StereoArgsJson(args.stereo);
  options["capture"] = fs::absolute(args.capture).string();
  options["track"] = TrackArgsJson(args.track);
  RunJournal journal(args.out, "run", options);
  SequenceWriter sequence(args.out, capture.rig().frame_rate_hz, args.track, &capture);
  if (!args.quiet) Info(capture.Describe());

  Progress progress("run", range.size(), args.quiet);
  Timer timer;
  int done = 0, computed = 0;
  for (int f = range.first; f < range.last; ++f, progress.Update(++done, "frame " + std::to_string(f))) {
    const bool tracked = sequence.last_tracked_frame() && f <= *sequence.last_tracked_frame();
    if (tracked && journal.IsFinished(f, recon.Outputs(f))) continue;
    json figures;
    std::vector<DepthMap> depths;
    PolyData mesh;
    FrameSet images;  // empty when read back: the sequence writer reads them itself
    if (journal.IsFinished(f, recon.Outputs(f))) {
      // Reconstructed before a kill, not yet tracked: read it back.
      figures = journal.root()["frames"][std::to_string(f)];
      for (int r : recon.references()) {
        depths.push_back(ReadDepthMapForCamera(recon.DepthPath(r, f), capture.rig().cameras[r]));
      }
      mesh = ReadPolyData(recon.MeshPath(f));
    } else {
      ReconstructionWriter::FrameResult result = recon.Process(f);
      for (const std::string& w : result.warnings) {
        journal.AddWarning(w);
        Warn(w);
      }
      figures = result.figures;
      depths = std::move(result.depth);
      mesh = std::move(result.mesh);
      images = std::move(result.frames);
      ++computed;
    }
    if (!tracked) {
      Timer track_timer;
      figures["track"] = sequence.Process(f, depths, mesh, images.images.empty() ? nullptr : &images);
      figures["seconds"]["track"] = track_timer.ElapsedSeconds();
    }
    journal.RecordFrame(f, figures);
  }
  sequence.Finish();
  progress.Finish();
  journal.Save();
  std::printf("run: %d frames, %d reconstructed now", range.size(), computed);
  if (computed > 0) std::printf(", %.2f s per frame", timer.ElapsedSeconds() / computed);
  std::printf(", peak memory %.0f MB\n", PeakResidentBytes() / 1e6);
  std::printf("  depth maps   %s/depth/<camera>/NNNNNN.exr\n", args.out.c_str());
  std::printf("  meshes       %s/meshes/NNNNNN.vtp (independent per frame)\n", args.out.c_str());
  PrintSequenceSummary(args.out, sequence);
  std::printf("  report       %s\n", journal.path().c_str());
  return 0;
}

}  // namespace

void AddTrackCommand(CLI::App& root, CommandRun* run) {
  auto args = std::make_shared<TrackCommandArgs>();
  CLI::App* app = root.add_subcommand(
      "track", "Track one template mesh through a reconstruction: a coherent VTK time series");
  app->add_option("--recon", args->recon, "Reconstruction folder written by `hair4d reconstruct`")
      ->required();
  app->add_option("--frames", args->frames, "Frame range A:B, half-open (default: all)");
  app->add_flag("--quiet", args->quiet, "No progress output");
  AddTrackOptions(app, &args->track);
  app->footer(
      "Writes RECON/sequence/hair_NNNNNN.vtp (points, triangles; point data vertex_id, normal,\n"
      "confidence, velocity in m/s; field data frame, time_s, key_frame, segment) and\n"
      "RECON/sequence/hair.pvd (timesteps in seconds), plus RECON/track.json. A killed run\n"
      "resumes from RECON/sequence/tracker_state.bin with the same results.");
  app->callback([args, run] { *run = [args] { return RunTrack(*args); }; });
}

void AddRunCommand(CLI::App& root, CommandRun* run) {
  auto args = std::make_shared<RunCommandArgs>();
  CLI::App* app = root.add_subcommand(
      "run", "Reconstruct and track in one streaming pass: capture folder to VTK mesh sequence");
  app->add_option("--capture", args->capture, "Capture folder (rig.json + one stream per camera)")
      ->required();
  app->add_option("--out", args->out, "Output folder; a killed run resumes without redoing frames")
      ->required();
  app->add_option("--frames", args->frames, "Frame range A:B, half-open (default: all)");
  app->add_flag("--quiet", args->quiet, "No progress output");
  AddStereoOptions(app, &args->stereo);
  AddTrackOptions(app, &args->track);
  app->callback([args, run] { *run = [args] { return RunAll(*args); }; });
}

}  // namespace hair4d::apps
