#include "apps/eval_command.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>

#include "core/io/vtk_polydata.h"
#include "core/util/file_util.h"
#include "core/util/progress.h"
#include "pipeline/scoring.h"

namespace hair4d::apps {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct EvalArgs {
  EvalRequest request;
  std::string json_path;
  bool quiet = false;
};

double Get(const json& j, const std::string& key) {
  return j.contains(key) && j[key].is_number() ? j[key].get<double>() : NAN;
}

void PrintRow(const std::string& name, const json& m) {
  std::printf("%-22s %9.3f %9.3f %8.1f%% %8.1f%% %8.1f%% %8.1f%% %9.3f %9.3f\n", name.c_str(),
              Get(m, "accuracy_median_mm"), Get(m, "accuracy_p90_mm"),
              100 * Get(m, "precision_2mm"), 100 * Get(m, "completeness_2mm"),
              100 * Get(m, "completeness_5mm"), 100 * Get(m, "f_score_2mm"),
              Get(m, "depth_error_median_mm"), Get(m, "depth_error_p90_mm"));
}

void PrintHeader() {
  std::printf("%-22s %9s %9s %9s %9s %9s %9s %9s %9s\n", "", "acc.med", "acc.p90", "prec<2mm",
              "comp<2mm", "comp<5mm", "F@2mm", "dz.med", "dz.p90");
  std::printf("%-22s %9s %9s %9s %9s %9s %9s %9s %9s\n", "", "mm", "mm", "", "", "", "", "mm",
              "mm");
}

void PrintReference(const std::string& ref, const json& summary) {
  std::printf("\nreference %s, %d frames (mean over frames)\n", ref.c_str(),
              summary["frames"].get<int>());
  PrintHeader();
  PrintRow("reconstruction", summary["reconstruction"]);
  PrintRow("smoothed truth 5x5", summary["smoothed_truth_5x5"]);
  if (summary.contains("direction")) {
    std::printf("3D direction error: median %.2f deg, p90 %.2f deg\n",
                Get(summary["direction"], "median_error_deg"),
                Get(summary["direction"], "p90_error_deg"));
  }
  if (summary.contains("orientation")) {
    std::printf("orientation error: median %.2f deg, above-median confidence %.2f deg\n",
                Get(summary["orientation"], "median_error_deg"),
                Get(summary["orientation"], "median_error_confident_deg"));
    std::printf("  smoothed truth 5x5: median %.2f deg, above-median coherence %.2f deg\n",
                Get(summary["orientation_smoothed_truth_5x5"], "median_error_deg"),
                Get(summary["orientation_smoothed_truth_5x5"], "median_error_confident_deg"));
  }
}

void PrintFusedPoints(const json& s) {
  std::printf("\nfused points, %d frames (mean over frames): %.0f points, %.0f true points\n",
              s["frames"].get<int>(), Get(s, "points"), Get(s, "truth_points"));
  std::printf(
      "accuracy median %.3f mm, p90 %.3f mm; precision %.1f%%, completeness %.1f%% "
      "(5 mm: %.1f%%), F %.1f%% at 2 mm\n",
      Get(s, "accuracy_median_mm"), Get(s, "accuracy_p90_mm"), 100 * Get(s, "precision_2mm"),
      100 * Get(s, "completeness_2mm"), 100 * Get(s, "completeness_5mm"),
      100 * Get(s, "f_score_2mm"));
  std::printf("3D direction error: median %.2f deg, p90 %.2f deg\n",
              Get(s, "direction_error_median_deg"), Get(s, "direction_error_p90_deg"));
}

void PrintSequence(const json& s) {
  const int segments = s["segments"].get<int>();
  std::printf("\nsequence: %d frames, topology constant: %s (%d segment%s)\n",
              s["frames"].get<int>(), s["topology_constant"].get<bool>() ? "yes" : "no", segments,
              segments == 1 ? "" : "s");
  std::printf(
      "  displacement error after %d frames: median %.2f mm, p90 %.2f mm (true motion "
      "median %.2f mm, tracked %.2f mm; share of the true motion followed: median %.2f)\n",
      s["displacement_after_frames"].get<int>(), Get(s, "displacement_error_median_mm"),
      Get(s, "displacement_error_p90_mm"), Get(s, "true_motion_median_mm"),
      Get(s, "tracked_motion_median_mm"), Get(s, "followed_share_median"));
  const std::string ref = s.value("flicker_reference", "");
  std::printf("    along %s's axis (depth) median %.2f mm, across it median %.2f mm\n", ref.c_str(),
              Get(s, "displacement_error_depth_median_mm"),
              Get(s, "displacement_error_across_median_mm"));
  std::printf("  jitter: %.3f mm tracked, %.3f mm truth, %.3f mm independent per-frame meshes\n",
              Get(s, "jitter_mm"), Get(s, "jitter_truth_mm"), Get(s, "jitter_independent_mm"));
  std::printf("  mesh accuracy (median vertex-to-strand): %.2f mm tracked, %.2f mm independent\n",
              Get(s, "mesh_accuracy_median_mm"), Get(s, "independent_mesh_accuracy_median_mm"));
  std::printf(
      "  mesh coverage (share of %s's true hair within 5 mm of a vertex): %.1f %% tracked "
      "(%d vertices), %.1f %% independent\n",
      ref.c_str(), 100 * Get(s, "mesh_coverage_5mm"), s.value("vertices", 0),
      100 * Get(s, "independent_mesh_coverage_5mm"));
  std::printf("  depth flicker (%s): %.2f mm mean |dz| between frames\n", ref.c_str(),
              Get(s, "depth_flicker_mean_mm"));
  if (!s.contains("chunk_boundaries")) return;
  for (const json& b : s["chunk_boundaries"]) {
    std::printf("  chunk seam at frame %d (%d frame steps): largest step %.2f mm median, ",
                b["frame"].get<int>(), b.value("seam_frames", 1), Get(b, "jump_median_mm"));
    if (std::isfinite(Get(b, "ratio"))) {
      std::printf("%.1fx the median frame-to-frame motion (%.2f mm)", Get(b, "ratio"),
                  Get(b, "frame_motion_median_mm"));
    } else {
      std::printf("no frame steps outside the seam among the scored frames to compare with");
    }
    std::printf("; truth moved %.2f mm there\n", Get(b, "true_motion_median_mm"));
  }
}

void PrintStrands(const json& s) {
  std::printf(
      "\nstrands, %d frames (mean over frames): %.0f strands, %.0f active; length median "
      "%.1f mm, p90 %.1f mm; %d frames without active strands\n",
      s["frames"].get<int>(), Get(s, "strands"), Get(s, "active_strands"),
      Get(s, "length_median_mm"), Get(s, "length_p90_mm"), s["empty_frames"].get<int>());
  std::printf(
      "  within %.0f mm and %.0f deg: precision %.1f%% of the strand length, recall %.1f%% of "
      "the visible true length (visible: %.1f%% of %.0f mm), F %.1f%%\n",
      Get(s, "match_distance_mm"), Get(s, "match_angle_deg"), 100 * Get(s, "precision_2mm_20deg"),
      100 * Get(s, "recall_2mm_20deg"), 100 * Get(s, "truth_visible_share"),
      Get(s, "truth_length_mm"), 100 * Get(s, "f_score_2mm_20deg"));
  std::printf(
      "  displacement error at frame %.0f: median %.2f mm, p90 %.2f mm (true motion median "
      "%.2f mm); jitter %.3f mm, truth %.3f mm\n",
      Get(s, "last_frame"), Get(s, "displacement_error_last_median_mm"),
      Get(s, "displacement_error_last_p90_mm"), Get(s, "true_motion_last_median_mm"),
      Get(s, "jitter_mm"), Get(s, "jitter_truth_mm"));
  std::printf("  ids constant: %s (%d ids, %d new, %d dropped, %d point-count changes)\n",
              s["ids_constant"].get<bool>() ? "yes" : "no", s["strand_ids"].get<int>(),
              s["new_strands"].get<int>(), s["dropped_ids"].get<int>(),
              s["point_count_changes"].get<int>());
}

void PrintHeadPose(const json& s) {
  std::printf(
      "\nhead pose, %d frames (%d with a pose, %d without): rotation error median %.2f deg, "
      "p90 %.2f deg, max %.2f deg; position error median %.2f mm, p90 %.2f mm, max %.2f mm "
      "(true rotation from the first posed frame: median %.1f deg)\n",
      s["frames"].get<int>(), s["frames_with_pose"].get<int>(),
      s["frames_without_pose"].get<int>() + s["frames_not_in_file"].get<int>(),
      Get(s, "rotation_error_median_deg"), Get(s, "rotation_error_p90_deg"),
      Get(s, "rotation_error_max_deg"), Get(s, "position_error_median_mm"),
      Get(s, "position_error_p90_mm"), Get(s, "position_error_max_mm"),
      Get(s, "true_rotation_median_deg"));
}

int RunEval(const EvalArgs& args) {
  std::map<std::string, std::unique_ptr<Progress>> bars;
  const EvalResult result =
      ScoreReconstruction(args.request, [&](const std::string& label, int done, int total) {
        std::unique_ptr<Progress>& bar = bars[label];
        if (!bar) bar = std::make_unique<Progress>(label, total, args.quiet);
        bar->Update(done, label);
      });
  const json& report = result.report;
  for (auto& [label, bar] : bars) bar->Finish();
  for (const auto& w : report.value("warnings", json::array())) Warn(w.get<std::string>());
  if (report.contains("references")) {
    for (const auto& [ref, scores] : report["references"].items())
      PrintReference(ref, scores["summary"]);
  }
  if (report.contains("fused_points")) PrintFusedPoints(report["fused_points"]["summary"]);
  if (report.contains("strands")) PrintStrands(report["strands"]["summary"]);
  if (report.contains("sequence")) PrintSequence(report["sequence"]);
  if (report.contains("head_pose")) PrintHeadPose(report["head_pose"]["summary"]);
  const fs::path json_path =
      args.json_path.empty() ? args.request.out / "eval.json" : fs::path(args.json_path);
  // The error images go beside the report: <report's folder>/eval/<camera>/.
  const fs::path image_dir = fs::absolute(json_path).parent_path() / "eval";
  WriteEvalImages(image_dir, result.images);
  WriteFileAtomically(json_path, report.dump(2) + "\n");
  std::printf("\neval: wrote %s and %zu error images in %s\n", json_path.string().c_str(),
              result.images.size(), image_dir.string().c_str());
  if (result.displacement_mesh) {
    const fs::path mesh_path = image_dir / "displacement_error.vtp";
    EnsureWritableDirectory(image_dir);
    WritePolyData(mesh_path, *result.displacement_mesh);
    std::printf(
        "eval: wrote %s (the last scored frame; colour by displacement_error_mm in ParaView)\n",
        mesh_path.string().c_str());
  }
  return 0;
}

}  // namespace

void AddEvalCommand(CLI::App& root, CommandRun* run) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* app = root.add_subcommand(
      "eval", "Score a reconstruction against a synthetic capture's ground truth (3D, in mm)");
  app->add_option("--capture", args->request.capture,
                  "Synthetic capture folder (with groundtruth/)")
      ->required();
  app->add_option("--out", args->request.out,
                  "Reconstruction folder (with depth/<camera>/, or only head/head_pose.json)")
      ->required();
  app->add_option("--reference", args->request.reference,
                  "Reference camera to score (default: every camera with depth maps)");
  app->add_option("--frames", args->request.frames, "Frame range A:B, half-open (default: all)");
  app->add_option("--json", args->json_path, "Where to write the report (default: OUT/eval.json)");
  app->add_option("--accuracy-every", args->request.accuracy_every,
                  "Sequence mesh accuracy on every n-th tracked frame (and the last), 1-1000")
      ->check(CLI::Range(1, 1000));
  app->add_flag("--error-images-every-frame", args->request.error_images_every_frame,
                "Write error images of every scored frame (default: the first of each view)");
  app->add_flag("--sequence-only", args->request.sequence_only,
                "Score only the tracked sequence (no depth maps, points or error images)");
  app->add_flag_callback(
      "--no-strands", [args] { args->request.score_strands = false; },
      "Do not score OUT/strands/ (default: scored when it exists)");
  app->add_flag("--quiet", args->quiet, "No progress output");
  app->footer(
      "Figures: accuracy = distance from each reconstructed point to the nearest true strand\n"
      "(median, p90, share within 2 mm = precision); completeness = share of true hair\n"
      "pixel-centre points within 2 / 5 mm of the reconstruction; F = 2PR/(P+R) at 2 mm; dz =\n"
      "per-pixel depth error on hair pixels (for reference only). 'smoothed truth 5x5' scores the\n"
      "true depth through a 5x5 median, as a yardstick. Orientation error is scored when\n"
      "OUT/orientation/ exists, the 3D direction error (angle to the nearest true strand's\n"
      "tangent) when OUT/direction/ exists; OUT/points/ (fused oriented points) is scored against\n"
      "the true hair points of every camera. Error images (depth 0-10 mm, direction 0-90 deg) go\n"
      "to eval/<camera>/ beside the report. When OUT/strands/ exists: per frame, the active\n"
      "strands' counts and lengths, precision (share of their length within 2 mm and 20 deg of\n"
      "a true strand) and recall (share of the true strands' visible length within 2 mm and 20\n"
      "deg of them), displacement error and jitter of strand points beside the truth's, and\n"
      "pictures of the strands over each camera's image (eval/<camera>/NNNNNN_strands.png).\n"
      "When\n"
      "OUT/sequence/hair.pvd exists: constant topology, displacement error (each vertex matched\n"
      "to the nearest true strand point in the first frame), jitter (mean |second difference| of\n"
      "vertex paths, beside the truth's and the independent per-frame meshes'), mesh accuracy\n"
      "and depth flicker. When OUT/head/head_pose.json exists and the capture has\n"
      "groundtruth/head/: the head pose error per frame, of the motion since the first frame\n"
      "with a pose (rotation in deg, head-centre position in mm: median, p90, max).");
  app->callback([args, run] { *run = [args] { return RunEval(*args); }; });
}

}  // namespace hair4d::apps
