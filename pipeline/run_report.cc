#include "pipeline/run_report.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>
#include <tuple>

#include "core/io/exr_map.h"
#include "core/io/image_io.h"
#include "core/util/error.h"
#include "core/util/file_util.h"
#include "core/util/subprocess.h"
#include "pipeline/output_folder.h"
#include "pipeline/python_env.h"
#include "pipeline/scoring.h"

namespace hair4d {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr char kThumbnailsFormat[] = "hair4d-report-thumbnails";
constexpr int kThumbnailsVersion = 1;
constexpr char kThumbnailsFile[] = "thumbnails.json";
constexpr int kMaxThumbnailFrames = 100;

fs::path ReportScript() { return SourcePath("scripts/run_report.py"); }

// The JSON object in `path`; FormatError naming it when it is not valid JSON or no object.
json ReadJsonObject(const fs::path& path) {
  json value;
  try {
    value = json::parse(ReadFile(path));
  } catch (const json::parse_error& e) {
    throw FormatError(path.string(), std::string("not valid JSON: ") + e.what());
  }
  if (!value.is_object()) throw FormatError(path.string(), "not a JSON object");
  return value;
}

// The frames run.json records (ascending); its `frames` is an object keyed by frame number.
std::vector<int> RecordedFrames(const json& run, const fs::path& path) {
  std::vector<int> frames;
  const auto it = run.find("frames");
  if (it == run.end()) return frames;
  if (!it->is_object()) throw FormatError(path.string(), "`frames` is not an object");
  for (const auto& [key, record] : it->items()) {
    const bool digits =
        !key.empty() && key.size() <= 9 && key.find_first_not_of("0123456789") == std::string::npos;
    if (!digits) {
      throw FormatError(path.string(), "`frames` has the key \"" + key + "\", not a frame number");
    }
    frames.push_back(std::stoi(key));
  }
  std::sort(frames.begin(), frames.end());
  return frames;
}

// Names of the folders in OUT/depth, OUT/orientation and OUT/eval (one per camera), sorted.
std::vector<std::string> CameraFolders(const fs::path& out) {
  std::set<std::string> names;
  for (const char* kind : {"depth", "orientation", "eval"}) {
    if (!fs::is_directory(out / kind)) continue;
    for (const auto& entry : fs::directory_iterator(out / kind)) {
      if (entry.is_directory()) names.insert(entry.path().filename().string());
    }
  }
  return {names.begin(), names.end()};
}

// A rig that only names the cameras: enough for OutputFolder's paths, which need no geometry.
Rig RigOfNames(const std::vector<std::string>& names) {
  Rig rig;
  for (const std::string& name : names) {
    Camera camera;
    camera.name = name;
    rig.cameras.push_back(camera);
  }
  return rig;
}

// The error images of eval/<camera>/ (NNNNNN_<name>.png): per name, the frames that have one.
std::map<std::string, std::vector<int>> EvalImagesOnDisk(const fs::path& dir) {
  std::map<std::string, std::vector<int>> frames_by_name;
  if (!fs::is_directory(dir)) return frames_by_name;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string file = entry.path().filename().string();
    if (file.size() < 12 || file.find_first_not_of("0123456789") != 6 || file[6] != '_' ||
        entry.path().extension() != ".png") {
      continue;
    }
    const std::string name = file.substr(7, file.size() - 11);
    frames_by_name[name].push_back(std::stoi(file.substr(0, 6)));
  }
  for (auto& [name, frames] : frames_by_name) std::sort(frames.begin(), frames.end());
  return frames_by_name;
}

cv::Mat Downscaled(const cv::Mat& image) {
  if (image.cols <= kReportThumbnailWidth_px) return image;
  const double scale = static_cast<double>(kReportThumbnailWidth_px) / image.cols;
  cv::Mat small;
  cv::resize(image, small,
             cv::Size(kReportThumbnailWidth_px,
                      std::max(1, static_cast<int>(std::lround(image.rows * scale)))),
             0, 0, cv::INTER_AREA);
  return small;
}

json ThumbnailJson(const ReportThumbnail& t) {
  json entry = {{"file", t.file},
                {"camera", t.camera},
                {"frame", t.frame},
                {"kind", t.kind},
                {"source", t.source.string()}};
  if (!t.name.empty()) entry["name"] = t.name;
  if (t.kind == "depth") {
    entry["depth_min_mm"] = t.depth_min_mm ? json(*t.depth_min_mm) : json();
    entry["depth_max_mm"] = t.depth_max_mm ? json(*t.depth_max_mm) : json();
  }
  return entry;
}

// The pictures of `frames`: per frame and reference view its depth map and orientation
// preview; the eval images of each camera and kind for up to `count` of their own frames.
std::vector<ReportThumbnail> WriteThumbnails(const OutputFolder& folder,
                                             const std::vector<int>& frames, int count,
                                             const fs::path& dir) {
  std::vector<ReportThumbnail> thumbnails;
  const Rig& rig = folder.rig();
  for (int frame : frames) {
    for (size_t i = 0; i < rig.cameras.size(); ++i) {
      const std::string& camera = rig.cameras[i].name;
      const int c = static_cast<int>(i);
      const fs::path depth_path = folder.DepthPath(c, frame);
      if (fs::exists(depth_path)) {
        ReportThumbnail t{"depth_" + camera + "_" + FrameFileName(frame, ".png"),
                          camera,
                          frame,
                          "depth",
                          "",
                          depth_path,
                          std::nullopt,
                          std::nullopt};
        double min_m = 0, max_m = 0;
        const cv::Mat picture = ColourDepthMap(ReadDepthMap(depth_path).depth_m, &min_m, &max_m);
        if (std::isfinite(min_m)) {
          t.depth_min_mm = min_m * 1e3;
          t.depth_max_mm = max_m * 1e3;
        }
        WriteImage(dir / t.file, Downscaled(picture));
        thumbnails.push_back(t);
      }
      const fs::path preview = folder.OrientationPreviewPath(c, frame);
      if (fs::exists(preview)) {
        ReportThumbnail t{"orientation_" + camera + "_" + FrameFileName(frame, ".png"),
                          camera,
                          frame,
                          "orientation",
                          "",
                          preview,
                          std::nullopt,
                          std::nullopt};
        WriteImage(dir / t.file, Downscaled(ReadColorImage(preview)));
        thumbnails.push_back(t);
      }
    }
  }
  const fs::path eval_dir = folder.path() / "eval";
  for (const Camera& camera : rig.cameras) {
    for (const auto& [name, on_disk] : EvalImagesOnDisk(eval_dir / camera.name)) {
      for (int frame : ChooseReportFrames(on_disk, count)) {
        const fs::path source = EvalImagePath(eval_dir, EvalImage{camera.name, frame, name, {}});
        ReportThumbnail t{"eval_" + camera.name + "_" + FrameFileName(frame, "_" + name + ".png"),
                          camera.name,
                          frame,
                          "eval",
                          name,
                          source,
                          std::nullopt,
                          std::nullopt};
        WriteImage(dir / t.file, Downscaled(ReadColorImage(source)));
        thumbnails.push_back(t);
      }
    }
  }
  // The page's grid: by frame, then camera, then depth, orientation, eval images.
  std::stable_sort(thumbnails.begin(), thumbnails.end(),
                   [](const ReportThumbnail& a, const ReportThumbnail& b) {
                     return std::tie(a.frame, a.camera) < std::tie(b.frame, b.camera);
                   });
  return thumbnails;
}

void WriteThumbnailList(const fs::path& path, const fs::path& out, const std::vector<int>& frames,
                        const std::vector<ReportThumbnail>& thumbnails) {
  json list = json::array();
  for (const ReportThumbnail& t : thumbnails) list.push_back(ThumbnailJson(t));
  const json root = {{"format", kThumbnailsFormat},
                     {"version", kThumbnailsVersion},
                     {"out", out.string()},
                     {"frames", frames},
                     {"thumbnail_width_px", kReportThumbnailWidth_px},
                     {"thumbnails", list}};
  WriteFileAtomically(path, root.dump(2) + "\n");
}

}  // namespace

void ReportOptions::Validate() const {
  RequireOption(thumbnail_frames >= 1 && thumbnail_frames <= kMaxThumbnailFrames, "ReportOptions",
                "thumbnail_frames", thumbnail_frames, "in [1, 100]");
}

std::vector<int> ChooseReportFrames(const std::vector<int>& frames, int count) {
  if (static_cast<int>(frames.size()) <= count) return frames;
  if (count <= 1) return {frames.front()};
  std::vector<int> chosen;
  const double step = static_cast<double>(frames.size() - 1) / (count - 1);
  for (int k = 0; k < count; ++k) {
    const int frame = frames[static_cast<size_t>(std::lround(k * step))];
    if (chosen.empty() || chosen.back() != frame) chosen.push_back(frame);
  }
  return chosen;
}

cv::Mat ColourDepthMap(const cv::Mat& depth_m, double* min_m, double* max_m) {
  CV_Assert(depth_m.type() == CV_32F);
  *min_m = std::numeric_limits<double>::quiet_NaN();
  *max_m = std::numeric_limits<double>::quiet_NaN();
  cv::Mat valid(depth_m.size(), CV_8U, cv::Scalar(0));
  double low = std::numeric_limits<double>::infinity(), high = -low;
  for (int y = 0; y < depth_m.rows; ++y) {
    const float* row = depth_m.ptr<float>(y);
    for (int x = 0; x < depth_m.cols; ++x) {
      if (std::isfinite(row[x]) && row[x] > 0) {
        valid.at<uchar>(y, x) = 255;
        low = std::min(low, static_cast<double>(row[x]));
        high = std::max(high, static_cast<double>(row[x]));
      }
    }
  }
  cv::Mat picture(depth_m.size(), CV_8UC3, cv::Scalar::all(0));
  if (!std::isfinite(low)) return picture;
  *min_m = low;
  *max_m = high;
  cv::Mat values = depth_m.clone(), levels, colour;
  cv::patchNaNs(values, low);
  const double span = high > low ? high - low : 1.0;
  values.convertTo(levels, CV_8U, 255.0 / span, -255.0 * low / span);  // saturates outside
  cv::applyColorMap(levels, colour, cv::COLORMAP_TURBO);
  colour.copyTo(picture, valid);
  return picture;
}

ReportSummary WriteRunReport(const fs::path& out, const ReportOptions& options,
                             const RunCallbacks& callbacks) {
  options.Validate();
  const fs::path run_path = out / "run.json";
  if (!fs::exists(run_path)) {
    throw IoError(run_path.string(),
                  "missing: `hair4d run` (or `hair4d reconstruct`) writes it; make the report "
                  "of the folder such a command wrote (its --out)");
  }
  const json run = ReadJsonObject(run_path);
  const std::vector<int> recorded = RecordedFrames(run, run_path);
  ReportSummary summary;
  for (const char* name : {"track.json", "strands.json", "eval.json"}) {
    if (fs::exists(out / name)) ReadJsonObject(out / name);  // a bad one is named here
  }
  summary.evaluated = fs::exists(out / "eval.json");
  summary.python = FindPython(options.python);
  RequirePythonModule(summary.python, "matplotlib", "matplotlib");
  if (!fs::exists(ReportScript())) throw IoError(ReportScript().string(), "missing");

  summary.html = options.html.empty() ? out / "report" / "index.html" : options.html;
  const fs::path dir =
      summary.html.parent_path().empty() ? fs::path(".") : summary.html.parent_path();
  EnsureWritableDirectory(dir);
  RemoveTemporaryLeftovers(dir);
  const OutputFolder folder(out, RigOfNames(CameraFolders(out)));
  summary.frames = ChooseReportFrames(recorded, options.thumbnail_frames);
  if (callbacks.info) {
    std::ostringstream text;
    text << "report: pictures of " << summary.frames.size() << " of " << recorded.size()
         << " frames into " << dir.string();
    callbacks.info(text.str());
  }
  summary.thumbnails = WriteThumbnails(folder, summary.frames, options.thumbnail_frames, dir);
  const fs::path list = dir / kThumbnailsFile;
  WriteThumbnailList(list, out, summary.frames, summary.thumbnails);

  if (callbacks.info) {
    callbacks.info("report: figures and page by " + ReportScript().string() + " (" +
                   summary.python + ")");
  }
  const ProcessResult result =
      RunProcess({summary.python, ReportScript().string(), "--out", out.string(), "--thumbnails",
                  list.string(), "--html", summary.html.string()});
  if (result.exit_code != 0) throw FormatError(ReportScript().string(), ScriptFailure(result));
  if (!fs::exists(summary.html)) throw IoError(summary.html.string(), "the script wrote no page");
  // What else it printed (e.g. a matplotlib warning) besides its list of figures.
  std::istringstream lines(result.output);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("figures: ", 0) != 0 && !line.empty() && callbacks.warn) callbacks.warn(line);
  }
  return summary;
}

}  // namespace hair4d
