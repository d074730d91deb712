#include "pipeline/masks.h"

#include <utility>

#include "core/io/capture_reader.h"
#include "core/io/image_io.h"
#include "core/util/error.h"
#include "core/util/file_util.h"
#include "core/util/timer.h"

namespace hair4d {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

bool IsFile(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

bool IsDir(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}

// True when `dir` holds a PNG anywhere below it.
bool HoldsImages(const fs::path& dir) {
  std::error_code ec;
  if (!IsDir(dir)) return false;
  for (auto it = fs::recursive_directory_iterator(dir, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (it->is_regular_file(ec) && it->path().extension() == ".png") return true;
  }
  return false;
}

std::string SizeText(int width, int height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

// <plates>/<cam>.png (or .jpg), checked against the rig's image size.
cv::Mat ReadPlate(const fs::path& plates, const Camera& cam) {
  fs::path file = plates / (cam.name + ".png");
  if (!IsFile(file) && IsFile(plates / (cam.name + ".jpg"))) file = plates / (cam.name + ".jpg");
  if (!IsFile(file)) {
    throw IoError(file.string(), "no background plate for camera '" + cam.name +
                                     "' (film the empty rig and save one frame per camera as "
                                     "<plates>/<camera>.png, or give --plates DIR)");
  }
  const cv::Mat plate = ReadColorImage(file);
  if (plate.cols != cam.width || plate.rows != cam.height) {
    throw MismatchError(file.string(), "plate is " + SizeText(plate.cols, plate.rows) +
                                           ", rig.json says " + SizeText(cam.width, cam.height));
  }
  return plate;
}

// The ground-truth folder of an evaluation (the request's, else the capture's).
fs::path TruthFolder(const MasksRequest& request, bool into_capture) {
  fs::path truth;
  const fs::path groundtruth = request.capture / "groundtruth" / "masks";
  if (!request.truth.empty()) {
    truth = request.truth;
  } else if (IsDir(groundtruth)) {
    truth = groundtruth;
  } else if (!into_capture && IsDir(request.capture / "masks")) {
    truth = request.capture / "masks";
  } else {
    throw IoError(groundtruth.string(),
                  "--eval needs ground-truth masks: none here (synthesise with `hair4d synth "
                  "--no-masks`, give --truth DIR, or write the estimate elsewhere with --out)");
  }
  if (!IsDir(truth)) throw IoError(truth.string(), "no ground-truth mask folder");
  return truth;
}

MaskScores ScoreMask(const cv::Mat& mask, const fs::path& truth_file,
                     const MaskEvalOptions& options) {
  if (!IsFile(truth_file)) {
    throw IoError(truth_file.string(), "no ground-truth mask for this frame");
  }
  const cv::Mat truth = ReadGrayImage(truth_file);
  if (truth.size() != mask.size()) {
    throw MismatchError(truth_file.string(), "ground-truth mask is " +
                                                 SizeText(truth.cols, truth.rows) + ", image is " +
                                                 SizeText(mask.cols, mask.rows));
  }
  return EvaluateMask(mask, truth, options);
}

json ScoresJson(const MaskScores& s) {
  return {{"hair_pixels", s.hair},
          {"not_hair_pixels", s.not_hair},
          {"do_not_care_pixels", s.do_not_care},
          {"true_positive_pixels", s.true_positive},
          {"false_positive_pixels", s.false_positive},
          {"false_negative_pixels", s.false_negative},
          {"false_positive_rate", s.FalsePositiveRate()},
          {"false_negative_rate", s.FalseNegativeRate()},
          {"quality", s.Quality()},
          {"false_share", s.FalseShare()}};
}

json OptionsJson(const PlateMaskOptions& o) {
  return {{"blur_sigma_px", o.blur_sigma_px},
          {"difference_threshold", o.difference_threshold},
          {"skin_key", o.skin_key},
          {"texture_radius_px", o.texture_radius_px},
          {"skin_max_texture", o.skin_max_texture},
          {"skin_r", o.skin_r},
          {"skin_g", o.skin_g},
          {"skin_max_chroma_distance", o.skin_max_chroma_distance},
          {"skin_min_value", o.skin_min_value},
          {"skin_grow_px", o.skin_grow_px},
          {"close_radius_px", o.close_radius_px},
          {"open_radius_px", o.open_radius_px},
          {"min_component_pixels", o.min_component_pixels},
          {"max_hole_pixels", o.max_hole_pixels}};
}

json EvaluationJson(const MasksEvaluation& eval, const MaskEvalOptions& options,
                    const std::vector<std::string>& cameras) {
  json out = {{"truth", eval.truth.string()},
              {"band_px", options.band_px},
              {"definitions",
               "H, B: truth hair / not hair each eroded by a disc of band_px (the rest is "
               "do-not-care); A: estimate; false_positive_rate = |B∩A|/|B|; "
               "false_negative_rate = |H\\A|/|H|; quality = |H∩A|/(|H∩A|+|B∩A|+|H\\A|); "
               "false_share = |B∩A|/(|H∩A|+|B∩A|)"},
              {"total", ScoresJson(eval.total)},
              {"cameras", json::array()}};
  for (size_t c = 0; c < cameras.size(); ++c) {
    json cj = ScoresJson(eval.per_camera[c]);
    cj["name"] = cameras[c];
    out["cameras"].push_back(cj);
  }
  return out;
}

}  // namespace

MasksReport MakeMasks(const MasksRequest& request, const RunCallbacks& callbacks) {
  const Timer timer;
  request.plate.Validate();
  request.eval_options.Validate();
  const fs::path& capture_dir = request.capture;
  const fs::path plates = request.plates.empty() ? capture_dir / "plates" : request.plates;
  const fs::path capture_masks = capture_dir / "masks";
  MasksReport report;
  report.out = request.out.empty() ? capture_masks : request.out;
  const fs::path& out = report.out;
  const bool into_capture = fs::weakly_canonical(out) == fs::weakly_canonical(capture_masks);

  CaptureReader reader = CaptureReader::Open(capture_dir);
  const Rig& rig = reader.rig();
  const FrameRange range = ParseFrameRange(request.frames, reader.frame_count());
  report.range = range;
  if (into_capture && range.size() != reader.frame_count()) {
    throw OptionsError("--frames", "'" + request.frames + "' covers " +
                                       std::to_string(range.size()) + " of " +
                                       std::to_string(reader.frame_count()) +
                                       " frames, but masks in " + capture_masks.string() +
                                       " must cover every frame (the capture reader requires "
                                       "it); use --out DIR to look at part of the capture");
  }
  if (HoldsImages(out) && !request.force) {
    throw IoError(out.string(),
                  "holds masks already; --force overwrites them (or give another --out)");
  }

  // Ground truth for eval: read before anything is overwritten.
  const int cams = static_cast<int>(rig.cameras.size());
  for (const Camera& cam : rig.cameras) report.cameras.push_back(cam.name);
  if (request.eval) {
    report.eval.emplace();
    report.eval->truth = TruthFolder(request, into_capture);
    report.eval->per_camera.resize(cams);
  }

  std::vector<cv::Mat> plate_images;
  for (const Camera& cam : rig.cameras) plate_images.push_back(ReadPlate(plates, cam));

  // Estimate everything first when writing over the masks the reader reads.
  for (const Camera& cam : rig.cameras) EnsureWritableDirectory(out / cam.name);
  if (callbacks.info) callbacks.info(reader.Describe());
  if (callbacks.progress) callbacks.progress(0, range.size(), range.first);
  json frames_json = json::array();
  std::vector<std::pair<fs::path, cv::Mat>> pending;  // into the capture: written after reading
  for (int f = range.first; f < range.last; ++f) {
    const FrameSet set = reader.Read(f);
    json frame = {{"frame", f}, {"cameras", json::array()}};
    for (int c = 0; c < cams; ++c) {
      const Camera& cam = rig.cameras[c];
      const PlateMaskResult r =
          EstimateHairMaskFromPlate(set.images[c], plate_images[c], request.plate);
      json cj = {{"name", cam.name},
                 {"hair_pixels", r.hair_pixels},
                 {"foreground_pixels", r.foreground_pixels},
                 {"skin_pixels", r.skin_pixels}};
      if (report.eval) {
        const MaskScores s = ScoreMask(
            r.mask, report.eval->truth / cam.name / FrameFileName(f, ".png"), request.eval_options);
        report.eval->per_camera[c] += s;
        report.eval->total += s;
        cj["eval"] = ScoresJson(s);
      }
      frame["cameras"].push_back(cj);
      const fs::path file = out / cam.name / FrameFileName(f, ".png");
      if (into_capture) {
        pending.emplace_back(file, r.mask);
      } else {
        WriteImage(file, r.mask);
      }
    }
    frames_json.push_back(frame);
    if (callbacks.progress) callbacks.progress(f - range.first + 1, range.size(), f);
  }
  for (const auto& [file, mask] : pending) WriteImage(file, mask);

  report.json_path = request.json_path.empty() ? out / "masks.json" : request.json_path;
  report.seconds = timer.ElapsedSeconds();
  report.json = {{"command", "masks"},
                 {"capture", capture_dir.string()},
                 {"plates", plates.string()},
                 {"out", out.string()},
                 {"frames", json::array({range.first, range.last})},
                 {"options", OptionsJson(request.plate)},
                 {"per_frame", frames_json},
                 {"seconds_total", report.seconds}};
  if (report.eval) {
    report.json["eval"] = EvaluationJson(*report.eval, request.eval_options, report.cameras);
  }
  return report;
}

void WriteMasksReport(const MasksReport& report) {
  const fs::path parent = report.json_path.parent_path();
  EnsureWritableDirectory(parent.empty() ? fs::path(".") : parent);
  WriteFileAtomically(report.json_path, report.json.dump(2) + "\n");
}

}  // namespace hair4d
