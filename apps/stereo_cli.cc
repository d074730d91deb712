#include "apps/stereo_cli.h"

#include <cmath>
#include <sstream>

#include "core/io/exr_map.h"
#include "core/io/image_io.h"
#include "core/io/vtk_polydata.h"
#include "core/orientation/orientation_preview.h"
#include "core/util/error.h"
#include "core/util/file_util.h"
#include "core/util/timer.h"

namespace hair4d::apps {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// σ of SmoothOrientationField, or 0 for off.
CLI::Validator SmoothingSigma() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        double sigma = -1;
        try {
          sigma = std::stod(text);
        } catch (const std::exception&) {
        }
        return sigma == 0 || (sigma >= 0.5 && sigma <= 16) ? ""
                                                           : "must be 0 (off) or in [0.5, 16]";
      },
      "0 or [0.5, 16]");
}

}  // namespace

void AddStereoOptions(CLI::App* app, StereoArgs* args) {
  app->add_option("--reference", args->reference,
                  "Reference camera whose depth map is computed (default: the first in rig.json)");
  app->add_flag("--all-references", args->all_references,
                "Compute a depth map for every camera as reference");
  app->add_flag("--save-orientation", args->save_orientation,
                "Also write orientation fields: orientation/<cam>/<frame>.exr (+ _l1, _l2 levels) "
                "and a colour preview .png (hue = orientation, brightness = confidence)");
  app->add_option("--data-term", args->data_term,
                  "Matching cost: orientation (Luo et al. 2012), ncc (colour baseline), or blend "
                  "((1 - w) orientation + w ncc, w = --ncc-weight)")
      ->check(CLI::IsMember({"orientation", "ncc", "blend"}));
  app->add_option("--ncc-weight", args->ncc_weight,
                  "Weight w of the colour NCC cost in --data-term blend, [0, 1]")
      ->check(CLI::Range(0.0, 1.0));
  app->add_option("--ncc-radius", args->ncc_radius,
                  "Half-size r of the NCC window ((2r+1)^2 pixels), [1, 15]")
      ->check(CLI::Range(1, 15));
  app->add_option("--aggregation", args->aggregation,
                  "Cost aggregation: guided (orientation-guided filter), box, or none")
      ->check(CLI::IsMember({"guided", "box", "none"}));
  app->add_option("--optimizer", args->optimizer,
                  "mrf (alpha-expansion graph cuts) or wta (winner-take-all)")
      ->check(CLI::IsMember({"mrf", "wta"}));
  app->add_option("--max-labels", args->max_labels,
                  "Cap on the depth labels N_d (one label moves the widest-baseline view by about "
                  "a pixel up to the cap), [2, 1024] (default 128)")
      ->check(CLI::Range(2, 1024));
  app->add_option("--levels", args->levels, "Orientation pyramid levels, [1, 5]")
      ->check(CLI::Range(1, 5));
  app->add_option("--orientation-smoothing", args->orientation_smoothing,
                  "Sigma (px) of a Gaussian average of the complex orientation field over the "
                  "hair mask; 0 = off, else [0.5, 16]")
      ->check(SmoothingSigma());
  app->add_option("--orientation-output-smoothing", args->orientation_output_smoothing,
                  "Sigma (px) of the same average applied to the orientation fields that "
                  "--save-orientation writes (not to the field the stereo matches), whose "
                  "confidence is then the coherence of the averaged orientations; 0 = write "
                  "the matching field, else [0.5, 16]")
      ->check(SmoothingSigma());
  app->add_option("--orientations", args->orientations, "Filter orientations, [4, 360]")
      ->check(CLI::Range(4, 360));
  app->add_flag("--no-refine", args->no_refine, "Skip sub-pixel refinement (integer labels)");
  app->add_option("--depth-range", args->depth_range,
                  "Depth range MIN:MAX of the labels, metres (default: from the masks' visual hull)");
  app->add_option("--lambda", args->lambda, "MRF smoothness weight λ, >= 0")
      ->check(CLI::NonNegativeNumber);
  app->add_option("--aggregation-radius", args->aggregation_radius,
                  "Aggregation box half-size r, pixels ((2r+1)^2 box), [1, 64]")
      ->check(CLI::Range(1, 64));
  app->add_option("--epipolar-eta", args->epipolar_eta,
                  "η of the orientation cost's epipolar-transversality weight, [0, 10]")
      ->check(CLI::Range(0.0, 10.0));
  app->add_flag("--no-propagation", args->no_propagation,
                "Search the full label range in every frame (default: a band around frame t-1's "
                "depth warped by optical flow; the first frame, key-frames and pixels without a "
                "prediction use the full range)");
  app->add_option("--max-speed", args->max_speed,
                  "Fastest hair motion the propagation band covers, m/s (> 0)")
      ->check(CLI::PositiveNumber);
  app->add_option("--temporal-weight", args->temporal_weight,
                  "Weight of the temporal data term per label from the prediction, >= 0")
      ->check(CLI::NonNegativeNumber);
  app->add_option("--key-frame-interval", args->key_frame_interval,
                  "Full label range every N frames (frame % N == 0); 0 = first frame only")
      ->check(CLI::NonNegativeNumber);
  app->add_flag("--no-flow", args->no_flow,
                "Propagate the previous depth at the same pixel (no optical flow)");
  app->add_flag("--view-support", args->view_support,
                "Clean-up: drop pixels whose depth no other view supports (its 3D point must land "
                "on another view's hair mask with a per-view orientation cost <= "
                "--view-support-max-cost)");
  app->add_option("--view-support-max-cost", args->view_support_max_cost,
                  "Largest per-view orientation cost that counts as support, (0, 2]")
      ->check(CLI::Range(0.0, 2.0));
  app->add_flag("--view-support-mask-only", args->view_support_mask_only,
                "View support from the masks alone (no cost threshold)");
  app->add_option("--view-support-min-views", args->view_support_min_views,
                  "Supporting views a pixel needs, [1, 16]")
      ->check(CLI::Range(1, 16));
  app->add_option("--free-space-check", args->free_space_gap_mm,
                  "Drop pixels lying more than MM millimetres in front of the depth another view "
                  "has at their projection (depth ordering): the other reference views' maps "
                  "with --all-references, else support maps of the other cameras at "
                  "--support-level; 0 = off (default 60)")
      ->check(CLI::NonNegativeNumber);
  app->add_option("--occlusion-research", args->occlusion_research_gap_mm,
                  "With label propagation, widen the band of the pixels whose predicted depth "
                  "lies more than MM millimetres behind points of --occlusion-min-views other "
                  "maps (as for --free-space-check) on the pixel's ray, forward to the nearest "
                  "such point; 0 = off (default 40)")
      ->check(CLI::NonNegativeNumber);
  app->add_option("--occlusion-check", args->occlusion_check_gap_mm,
                  "Drop the pixels whose depth lies more than MM millimetres behind points of "
                  "--occlusion-min-views other maps on the pixel's ray; 0 = off (default 0)")
      ->check(CLI::NonNegativeNumber);
  app->add_option("--occlusion-min-views", args->occlusion_min_views,
                  "Other maps that must hide a pixel for --occlusion-research and "
                  "--occlusion-check, [1, 16] (default 2)")
      ->check(CLI::Range(1, 16));
  app->add_option("--support-level", args->support_level,
                  "Support maps of the depth-ordering checks with one reference view: 1/2^L of the "
                  "capture's resolution, [0, 3] (default 1)")
      ->check(CLI::Range(0, 3));
  app->add_option("--support-interval", args->support_interval,
                  "With label propagation, solve each support map every K frames (one camera "
                  "per frame at 3 with four cameras) and carry it forward by optical flow in "
                  "between; 1 = solve all every frame, [1, 64] (default 3)")
      ->check(CLI::Range(1, 64));
  app->add_option("--free-space-min-views", args->free_space_min_views,
                  "Other views whose free space a pixel must violate to be dropped, [1, 16]")
      ->check(CLI::Range(1, 16));
  app->add_option("--threads", args->threads, "Worker threads, [1, 64]")->check(CLI::Range(1, 64));
}

FrameStereoOptions MakeStereoOptions(const StereoArgs& args) {
  FrameStereoOptions o;
  o.data_term = args.data_term == "ncc"     ? DataTerm::kColorNcc
                 : args.data_term == "blend" ? DataTerm::kBlend
                                             : DataTerm::kOrientation;
  o.ncc_weight = args.ncc_weight;
  o.ncc_cost.window_radius_px = args.ncc_radius;
  o.aggregation.method = args.aggregation == "box"    ? AggregationMethod::kBox
                         : args.aggregation == "none" ? AggregationMethod::kNone
                                                      : AggregationMethod::kGuided;
  o.optimizer = args.optimizer == "wta" ? Optimizer::kWinnerTakeAll : Optimizer::kMrf;
  o.orientation.num_levels = args.levels;
  o.orientation.smoothing_sigma_px = args.orientation_smoothing;
  o.label_range.max_labels = args.max_labels;
  o.orientation_cost.level_weights.assign(args.levels, 1.0);
  o.filter_bank.num_orientations = args.orientations;
  o.refine = !args.no_refine;
  o.mrf.lambda = args.lambda;
  o.aggregation.radius_px = args.aggregation_radius;
  o.orientation_cost.epipolar_eta = args.epipolar_eta;
  o.propagation.max_speed_m_per_s = args.max_speed;
  o.propagation.temporal_weight = args.temporal_weight;
  o.view_support.enabled = args.view_support;
  o.view_support.max_view_cost =
      args.view_support_mask_only ? std::nullopt : std::optional<double>(args.view_support_max_cost);
  o.view_support.min_views = args.view_support_min_views;
  o.filter_bank.num_threads = o.orientation_cost.num_threads = o.ncc_cost.num_threads =
      o.aggregation.num_threads = args.threads;
  if (!args.depth_range.empty()) {
    const size_t colon = args.depth_range.find(':');
    double a = NAN, b = NAN;
    try {
      if (colon == std::string::npos) throw std::invalid_argument("no colon");
      a = std::stod(args.depth_range.substr(0, colon));
      b = std::stod(args.depth_range.substr(colon + 1));
    } catch (const std::exception&) {
      throw OptionsError("--depth-range", "'" + args.depth_range + "' is not MIN:MAX in metres");
    }
    if (!(a > 0 && b > a)) {
      throw OptionsError("--depth-range", "'" + args.depth_range + "' must satisfy 0 < MIN < MAX");
    }
    o.depth_range = DepthRange{a, b};
  }
  o.Validate();
  return o;
}

json StereoArgsJson(const StereoArgs& a) {
  const bool support = a.depth_ordering() && !a.all_references;  // support maps are made
  return {{"reference", a.reference},   {"all_references", a.all_references},
          {"max_labels", a.max_labels},
          {"save_orientation", a.save_orientation}, {"data_term", a.data_term},
          {"ncc_weight", a.ncc_weight}, {"ncc_radius", a.ncc_radius},
          {"aggregation", a.aggregation}, {"optimizer", a.optimizer},
          {"levels", a.levels},         {"orientations", a.orientations},
          {"orientation_smoothing_px", a.orientation_smoothing},
          {"orientation_output_smoothing_px", a.orientation_output_smoothing},
          {"refine", !a.no_refine},     {"depth_range", a.depth_range},
          {"lambda", a.lambda},         {"aggregation_radius", a.aggregation_radius},
          {"epipolar_eta", a.epipolar_eta}, {"propagation", !a.no_propagation},
          {"max_speed_m_per_s", a.max_speed}, {"temporal_weight", a.temporal_weight},
          {"key_frame_interval", a.key_frame_interval}, {"flow", !a.no_flow},
          {"view_support", a.view_support},
          {"view_support_max_cost", a.view_support_mask_only ? json(nullptr) : json(a.view_support_max_cost)},
          {"view_support_min_views", a.view_support_min_views},
          {"free_space_gap_mm", a.free_space_gap_mm},
          {"free_space_min_views", a.free_space_min_views},
          {"occlusion_research_gap_mm", a.occlusion_research_gap_mm},
          {"occlusion_check_gap_mm", a.occlusion_check_gap_mm},
          {"occlusion_min_views", a.occlusion_min_views},
          {"support_level", support ? json(a.support_level) : json(nullptr)},
          {"support_interval", support ? json(a.support_interval) : json(nullptr)}};
}

ReconstructionWriter::ReconstructionWriter(CaptureReader* capture, const fs::path& out,
                                           const StereoArgs& args)
    : capture_(capture), out_(out), args_(args) {
  const Rig& rig = capture->rig();
  if (args.all_references) {
    for (size_t i = 0; i < rig.cameras.size(); ++i) references_.push_back(static_cast<int>(i));
  } else if (args.reference.empty()) {
    references_.push_back(0);
  } else {
    const auto index = rig.FindCamera(args.reference);
    if (!index) {
      std::string names;
      for (const Camera& c : rig.cameras) names += (names.empty() ? "" : ", ") + c.name;
      throw OptionsError("--reference", "camera '" + args.reference + "' is not in " +
                                            (capture->capture_dir() / "rig.json").string() +
                                            " (cameras: " + names + ")");
    }
    references_.push_back(*index);
  }
  FreeSpaceOptions free_space;
  free_space.min_violated_views = args.free_space_min_views;
  free_space.Validate();
  occlusion_research_.min_views = occlusion_check_.min_views = args.occlusion_min_views;
  if (args.occlusion_research_gap_mm > 0) {
    occlusion_research_.min_gap_m = 1e-3 * args.occlusion_research_gap_mm;
  }
  if (args.occlusion_check_gap_mm > 0) {
    occlusion_check_.min_gap_m = 1e-3 * args.occlusion_check_gap_mm;
  }
  occlusion_research_.Validate();
  occlusion_check_.Validate();
  const FrameStereoOptions options = MakeStereoOptions(args);
  stereo_ = std::make_unique<FrameStereo>(rig, options);
  if (args.depth_ordering() && references_.size() == 1) {
    SupportViewOptions support;
    support.level = args.support_level;
    support.solve_interval = args.support_interval;
    try {
      support.Validate();
    } catch (const OptionsError&) {
      throw OptionsError("--support-level", std::to_string(args.support_level) + " is not in [0, 3]");
    }
    support_ = std::make_unique<SupportViews>(rig, options, support);
  }
  warp_options_.use_flow = !args.no_flow;
  // The reference view's flow at half resolution: a quarter of the time, and the band
  // covers the difference (docs/BENCHMARKS.md, issue 4, "Per-frame stereo with the check
  // on, faster"). The support maps' images are at half resolution already.
  support_warp_options_ = warp_options_;
  warp_options_.flow_level = 1;
}

fs::path ReconstructionWriter::DepthPath(int reference, int frame) const {
  return out_ / "depth" / capture_->rig().cameras[reference].name / FrameFileName(frame, ".exr");
}

fs::path ReconstructionWriter::SupportPath(int camera, int frame) const {
  return out_ / "support" / capture_->rig().cameras[camera].name / FrameFileName(frame, ".exr");
}

fs::path ReconstructionWriter::UncheckedPath(int reference, int frame) const {
  return out_ / "unchecked" / capture_->rig().cameras[reference].name / FrameFileName(frame, ".exr");
}

fs::path ReconstructionWriter::PredictionSourcePath(int reference, int frame) const {
  return args_.depth_ordering() ? UncheckedPath(reference, frame) : DepthPath(reference, frame);
}

fs::path ReconstructionWriter::MeshPath(int frame) const {
  return out_ / "meshes" / FrameFileName(frame, ".vtp");
}

std::vector<fs::path> ReconstructionWriter::Outputs(int frame) const {
  std::vector<fs::path> outputs;
  for (int r : references_) outputs.push_back(DepthPath(r, frame));
  outputs.push_back(MeshPath(frame));
  if (args_.depth_ordering()) {
    for (int r : references_) outputs.push_back(UncheckedPath(r, frame));
  }
  if (support_) {
    for (size_t c = 0; c < capture_->rig().cameras.size(); ++c) {
      if (static_cast<int>(c) != references_[0]) outputs.push_back(SupportPath(static_cast<int>(c), frame));
    }
  }
  if (args_.save_orientation) {
    for (int r : references_) {
      outputs.push_back(out_ / "orientation" / capture_->rig().cameras[r].name /
                        FrameFileName(frame, ".exr"));
    }
  }
  return outputs;
}

namespace {

ExrHeader HeaderFor(const Camera& camera, int frame, const std::string& kind) {
  ExrHeader h;
  h.kind = kind;
  h.camera = camera.name;
  h.frame = frame;
  h.K = camera.K();
  h.cam_from_world.setIdentity();
  h.cam_from_world.topLeftCorner<3, 3>() = camera.R;
  h.cam_from_world.topRightCorner<3, 1>() = camera.t;
  return h;
}

// The file of `depth` (a map of depth.camera, made from every camera of `rig`): the
// label range in the header.
DepthMapFile DepthFileFor(const Rig& rig, const DepthMap& depth, int frame) {
  DepthMapFile file;
  file.header = HeaderFor(depth.camera, frame, "depth");
  file.header.units = "metres";
  file.header.depth_min_m = depth.labels.depth_min_m;
  file.header.depth_max_m = depth.labels.depth_max_m;
  for (const Camera& camera : rig.cameras) file.header.source_views.push_back(camera.name);
  file.depth_m = depth.depth_m;
  file.confidence = depth.confidence;
  return file;
}

}  // namespace

std::vector<DepthMap> ReconstructionWriter::SupportMaps(int frame, const std::vector<cv::Mat>& images,
                                                        bool propagate, json* solved) {
  const Rig& rig = capture_->rig();
  const Rig& small = support_->rig();
  const int level = args_.support_level;
  std::vector<DepthPrediction> predictions(rig.cameras.size());
  if (propagate && previous_frame_ == frame - 1) {
    for (size_t c = 0; c < rig.cameras.size(); ++c) {
      const int camera = static_cast<int>(c);
      if (camera == references_[0] || !fs::exists(SupportPath(camera, frame - 1))) continue;
      const DepthMap previous = ReadDepthMapForCamera(SupportPath(camera, frame - 1), small.cameras[c]);
      predictions[c] = WarpDepthPrediction(previous.depth_m, DownsampledImage(previous_images_[c], level),
                                           DownsampledImage(images[c], level), support_warp_options_);
    }
  }
  std::vector<DepthMap> maps =
      support_->Reconstruct(images, stereo_->pyramids(), references_[0], predictions, nullptr, frame);
  size_t m = 0;
  *solved = json::array();
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    if (static_cast<int>(c) == references_[0]) continue;
    if (support_->Solves(frame, static_cast<int>(c), !predictions[c].empty())) {
      solved->push_back(rig.cameras[c].name);
    }
    const DepthMap& map = maps[m++];
    WriteDepthMap(SupportPath(static_cast<int>(c), frame), DepthFileFor(rig, map, frame));
  }
  return maps;
}

ReconstructionWriter::FrameResult ReconstructionWriter::Process(int frame) {
  FrameResult result;
  Timer read_timer;
  FrameSet set = capture_->Read(frame);
  json seconds = {{"read", read_timer.ElapsedSeconds()}};
  stereo_->SetFrame(set.images, set.masks);
  seconds["orientation"] = stereo_->orientation_seconds();
  const Rig& rig = capture_->rig();

  // Label propagation: is there a frame t−1 to predict from?
  const bool key_frame = frame == 0 || (args_.key_frame_interval > 0 && frame % args_.key_frame_interval == 0);
  const bool propagate = !args_.no_propagation && !key_frame;
  if (propagate && previous_frame_ != frame - 1) {
    bool any = false;
    for (int r : references_) any = any || fs::exists(PredictionSourcePath(r, frame - 1));
    if (any) {
      Timer timer;
      previous_images_ = capture_->Read(frame - 1).images;
      previous_frame_ = frame - 1;
      seconds["read"] = seconds["read"].get<double>() + timer.ElapsedSeconds();
    }
  }

  // With one reference view, the support maps come first: --occlusion-research then
  // widens the band of the pixels whose prediction they hide forward to the hiding
  // surface. Such a pixel's band holds a depth behind a surface other views see, often a
  // patch the stereo placed behind the true hair in an earlier frame, which the band
  // would otherwise keep (docs/BENCHMARKS.md, issue 4, "Points behind the hair").
  std::vector<DepthMap> support_maps;
  json support_solved;  // the support maps solved this frame (the others carried forward)
  if (support_) {
    Timer timer;
    support_maps = SupportMaps(frame, set.images, propagate, &support_solved);
    seconds["support"] = timer.ElapsedSeconds();
  }
  std::vector<const DepthMap*> support_pointers;
  for (const DepthMap& map : support_maps) support_pointers.push_back(&map);

  std::vector<FrameStereoSummary> summaries(references_.size());
  std::vector<DepthMap> depths(references_.size());
  std::vector<int> researched(references_.size(), 0);  // predicted pixels with a widened band
  for (size_t i = 0; i < references_.size(); ++i) {
    const int r = references_[i];
    FrameStereoSummary& summary = summaries[i];
    DepthPrediction prediction;
    if (propagate && previous_frame_ == frame - 1 && fs::exists(PredictionSourcePath(r, frame - 1))) {
      Timer timer;
      const DepthMapFile previous = ReadDepthMap(PredictionSourcePath(r, frame - 1));
      prediction = WarpDepthPrediction(previous.depth_m, previous_images_[r], set.images[r],
                                       warp_options_);
      if (support_ && args_.occlusion_research_gap_mm > 0) {
        researched[i] = WidenOccludedPrediction(occlusion_research_, rig.cameras[r],
                                                 support_pointers, &prediction);
      }
      seconds["prediction"] = seconds.value("prediction", 0.0) + timer.ElapsedSeconds();
    }
    depths[i] = stereo_->Reconstruct(r, &summary, prediction.empty() ? nullptr : &prediction);
    for (const auto& [stage, s] : summary.seconds) seconds[stage] = seconds.value(stage, 0.0) + s;
    if (!summary.warning.empty()) {
      result.warnings.push_back("frame " + std::to_string(frame) + ": " + summary.warning);
    }
  }

  // Depth-ordering clean-up (view_support.h): each reference map is checked against
  // the other reference views' maps as the stereo made them or, with one reference
  // view, against the support maps of the other cameras (support_views.h). The maps as
  // the stereo made them go to unchecked/: the next frame predicts from them, since
  // a pixel the check drops still holds the depth its matches found, and predicting
  // from the holes instead lost hair over the following frames (docs/BENCHMARKS.md,
  // issue 3, "Fifth pass").
  std::vector<FreeSpaceSummary> free_space(references_.size());
  std::vector<OcclusionSummary> occluded(references_.size());
  if (args_.depth_ordering()) {
    std::vector<DepthMap> unchecked = depths;  // deep copies: depths[i] is edited in place
    for (size_t i = 0; i < unchecked.size(); ++i) {
      unchecked[i].depth_m = unchecked[i].depth_m.clone();
      unchecked[i].confidence = unchecked[i].confidence.clone();
      WriteDepthMap(UncheckedPath(references_[i], frame), DepthFileFor(rig, unchecked[i], frame));
    }
    Timer timer;
    FreeSpaceOptions options;
    options.min_gap_m = 1e-3 * args_.free_space_gap_mm;
    options.min_violated_views = args_.free_space_min_views;
    for (size_t i = 0; i < depths.size(); ++i) {
      std::vector<const DepthMap*> others = support_pointers;
      if (!support_) {
        for (size_t o = 0; o < unchecked.size(); ++o) {
          if (o != i) others.push_back(&unchecked[o]);
        }
      }
      if (args_.free_space_gap_mm > 0) free_space[i] = CheckFreeSpace(options, others, &depths[i]);
      if (args_.occlusion_check_gap_mm > 0) {
        occluded[i] = CheckOcclusion(occlusion_check_, others, &depths[i]);
      }
      summaries[i].valid_pixels -= free_space[i].dropped_px + occluded[i].dropped_px;
    }
    seconds["free_space"] = timer.ElapsedSeconds();
  }

  json views = json::object();
  for (size_t i = 0; i < references_.size(); ++i) {
    const int r = references_[i];
    const Camera& camera = rig.cameras[r];
    const FrameStereoSummary& summary = summaries[i];
    DepthMap& depth = depths[i];
    Timer write_timer;
    WriteDepthMap(DepthPath(r, frame), DepthFileFor(rig, depth, frame));

    if (args_.save_orientation) {
      const OrientationPyramid& pyramid = stereo_->pyramids()[r];
      for (int l = 0; l < pyramid.num_levels(); ++l) {
        const OrientationField f =
            args_.orientation_output_smoothing > 0
                ? SmoothOrientationField(pyramid.levels[l], args_.orientation_output_smoothing,
                                         SmoothedConfidence::kCoherence)
                : pyramid.levels[l];
        OrientationFile of;
        of.header = HeaderFor(camera, frame, "orientation");
        of.header.units = "level " + std::to_string(l);
        of.re = f.re;
        of.im = f.im;
        of.confidence = f.confidence;
        const std::string suffix = l == 0 ? ".exr" : "_l" + std::to_string(l) + ".exr";
        const fs::path dir = out_ / "orientation" / camera.name;
        WriteOrientationField(dir / (FrameFileName(frame, "") + suffix), of);
        if (l == 0) WriteImage(dir / FrameFileName(frame, ".png"), OrientationPreview(f));
      }
    }
    seconds["write"] = seconds.value("write", 0.0) + write_timer.ElapsedSeconds();
    views[camera.name] = {{"hair_pixels", summary.hair_pixels},
                          {"valid_pixels", summary.valid_pixels},
                          {"labels", summary.labels},
                          {"depth_min_m", summary.depth_range.depth_min_m},
                          {"depth_max_m", summary.depth_range.depth_max_m},
                          {"mask_estimated", summary.mask_estimated},
                          {"no_hair", summary.no_hair},
                          {"mrf_initial_energy", summary.mrf.initial_energy},
                          {"mrf_final_energy", summary.mrf.final_energy},
                          {"mrf_sweeps", summary.mrf.sweeps},
                          {"propagated", summary.propagated},
                          {"predicted_pixels", summary.predicted_pixels},
                          {"mean_band_labels", summary.mean_band_labels},
                          {"label_work_share", summary.label_work_share},
                          {"prediction_error_p50_mm", summary.prediction_error_p50_mm},
                          {"prediction_error_p90_mm", summary.prediction_error_p90_mm},
                          {"prediction_error_p99_mm", summary.prediction_error_p99_mm},
                          {"support_dropped_pixels", summary.view_support.dropped_px},
                          {"support_outside_mask_pixels", summary.view_support.outside_mask_px},
                          {"free_space_dropped_pixels", free_space[i].dropped_px},
                          {"occlusion_dropped_pixels", occluded[i].dropped_px},
                          {"occlusion_researched_pixels", researched[i]}};
    result.depth.push_back(std::move(depth));
  }

  // Per-frame surface: the union of the reference views' depth meshes.
  Timer mesh_timer;
  for (const DepthMap& depth : result.depth) {
    PolyData part = DepthMapToMesh(mesh_options_, depth);
    const int offset = static_cast<int>(result.mesh.points.size());
    if (result.mesh.points.empty()) {
      result.mesh = std::move(part);
      continue;
    }
    for (auto& t : part.triangles) result.mesh.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
    result.mesh.points.insert(result.mesh.points.end(), part.points.begin(), part.points.end());
    for (auto& array : result.mesh.point_arrays) {
      const PointArray* other = part.FindArray(array.name);
      if (other != nullptr) array.values.insert(array.values.end(), other->values.begin(), other->values.end());
    }
  }
  result.mesh.field_values = {{"frame", frame}, {"time_s", frame / rig.frame_rate_hz}};
  WritePolyData(MeshPath(frame), result.mesh);
  seconds["mesh"] = mesh_timer.ElapsedSeconds();
  previous_images_ = set.images;
  previous_frame_ = frame;
  result.frames = std::move(set);
  double total = 0;
  for (auto it = seconds.begin(); it != seconds.end(); ++it) total += it->get<double>();
  seconds["total"] = total;
  result.figures = {{"seconds", seconds}, {"views", views},
                    {"mesh_vertices", result.mesh.points.size()},
                    {"mesh_triangles", result.mesh.triangles.size()}};
  if (support_) result.figures["support_solved"] = support_solved;
  return result;
}

DepthMap ReadDepthMapForCamera(const fs::path& path, const Camera& camera) {
  const DepthMapFile file = ReadDepthMap(path);
  if (file.depth_m.cols != camera.width || file.depth_m.rows != camera.height) {
    throw MismatchError(path.string(), "depth map is " + std::to_string(file.depth_m.cols) + "x" +
                                           std::to_string(file.depth_m.rows) + ", camera '" +
                                           camera.name + "' is " + std::to_string(camera.width) +
                                           "x" + std::to_string(camera.height));
  }
  DepthMap depth;
  depth.camera = camera;
  depth.depth_m = file.depth_m;
  depth.confidence = file.confidence;
  if (std::isfinite(file.header.depth_min_m) && std::isfinite(file.header.depth_max_m)) {
    depth.labels.depth_min_m = file.header.depth_min_m;
    depth.labels.depth_max_m = file.header.depth_max_m;
  }
  return depth;
}

}  // namespace hair4d::apps
