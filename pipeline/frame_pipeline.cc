#include "pipeline/frame_pipeline.h"

#include <cmath>

#include "core/util/error.h"
#include "core/util/timer.h"
#include "temporal/depth_warp.h"

namespace hair4d {
using nlohmann::json;

namespace {

// One view's pixels with a depth and a direction as oriented points (raster order), `view`
// the camera's index in the rig.
OrientedPoints PointsOfMap(const LineMap& map, int view) {
  OrientedPoints points;
  for (int y = 0; y < map.depth_m.rows; ++y) {
    for (int x = 0; x < map.depth_m.cols; ++x) {
      const float d = map.depth_m.at<float>(y, x);
      const cv::Vec3f t = map.direction.at<cv::Vec3f>(y, x);
      if (!(d > 0) || !std::isfinite(d) || !std::isfinite(t[0])) continue;
      points.positions.push_back(map.camera.BackProject(Eigen::Vector2d(x, y), d).cast<float>());
      points.directions.emplace_back(t[0], t[1], t[2]);
      points.confidence.push_back(map.confidence.at<float>(y, x));
      points.view.push_back(view);
    }
  }
  return points;
}

}  // namespace

FramePipeline::FramePipeline(const Rig& rig, const ReconstructOptions& options)
    : rig_(rig), options_(options) {
  options_.Validate();
  if (options_.all_references) {
    for (size_t i = 0; i < rig.cameras.size(); ++i) references_.push_back(static_cast<int>(i));
  } else if (options_.reference.empty()) {
    references_.push_back(0);
  } else {
    const auto index = rig.FindCamera(options_.reference);
    if (!index) {
      std::string names;
      for (const Camera& c : rig.cameras) names += (names.empty() ? "" : ", ") + c.name;
      throw OptionsError("--reference", "camera '" + options_.reference +
                                            "' is not in rig.json (cameras: " + names + ")");
    }
    references_.push_back(*index);
  }
  stereo_ = std::make_unique<FrameStereo>(rig, options_.stereo);
  if (options_.DepthOrdering() && references_.size() == 1) {
    support_ = std::make_unique<SupportMaps>(rig, options_.stereo, options_.support);
  }
  support_warp_ = options_.warp;
  support_warp_.flow_level = 0;
}

FramePipeline::~FramePipeline() = default;

const Rig* FramePipeline::support_rig() const { return support_ ? &support_->rig() : nullptr; }

bool FramePipeline::Propagates(int frame) const {
  const int interval = options_.key_frame_interval;
  const bool key_frame = frame == 0 || (interval > 0 && frame % interval == 0);
  return options_.propagation && !key_frame;
}

std::vector<DepthMap> FramePipeline::MakeSupportMaps(int frame, const std::vector<cv::Mat>& images,
                                                     const FrameState& previous, bool propagate,
                                                     json* solved) {
  const int level = options_.support.level;
  std::vector<DepthPrediction> predictions(rig_.cameras.size());
  if (propagate && previous.frame == frame - 1) {
    for (size_t c = 0; c < rig_.cameras.size(); ++c) {
      if (static_cast<int>(c) == references_[0] || c >= previous.support_depth_m.size() ||
          previous.support_depth_m[c].empty()) {
        continue;
      }
      predictions[c] = WarpDepthPrediction(previous.support_depth_m[c],
                                           DownsampledImage(previous.images[c], level),
                                           DownsampledImage(images[c], level), support_warp_);
    }
  }
  std::vector<DepthMap> maps = support_->Reconstruct(images, stereo_->pyramids(), references_[0],
                                                     predictions, nullptr, frame);
  *solved = json::array();
  for (size_t c = 0; c < rig_.cameras.size(); ++c) {
    if (static_cast<int>(c) == references_[0]) continue;
    if (support_->Solves(frame, static_cast<int>(c), !predictions[c].empty())) {
      solved->push_back(rig_.cameras[c].name);
    }
  }
  return maps;
}

FrameResult FramePipeline::Process(FrameSet set, const FrameState& previous) {
  FrameResult result;
  const int frame = set.frame;
  result.frame = frame;
  stereo_->SetFrame(set.images, set.masks);
  json seconds = {{"orientation", stereo_->orientation_seconds()}};

  const bool propagate = Propagates(frame);
  const bool have_previous = propagate && previous.frame == frame - 1;

  // With one reference view the support maps come first: the occlusion widening then
  // widens the band of the pixels whose prediction they hide forward to the hiding surface.
  json support_solved;  // the support maps solved this frame (the others carried forward)
  if (support_) {
    Timer timer;
    result.support = MakeSupportMaps(frame, set.images, previous, propagate, &support_solved);
    seconds["support"] = timer.ElapsedSeconds();
  }
  std::vector<const DepthMap*> support_pointers;
  for (const DepthMap& map : result.support) support_pointers.push_back(&map);

  const size_t n = references_.size();
  std::vector<FrameStereoSummary> summaries(n);
  std::vector<DepthMap> depths(n);
  std::vector<int> widened(n, 0);  // predicted pixels with a widened band
  for (size_t i = 0; i < n; ++i) {
    const int r = references_[i];
    DepthPrediction prediction;
    if (have_previous && i < previous.prediction_depth_m.size() &&
        !previous.prediction_depth_m[i].empty()) {
      Timer timer;
      prediction = WarpDepthPrediction(previous.prediction_depth_m[i], previous.images[r],
                                       set.images[r], options_.warp);
      if (support_ && options_.occlusion_widening) {
        widened[i] = WidenOccludedPrediction(options_.occlusion, rig_.cameras[r], support_pointers,
                                             &prediction);
      }
      seconds["prediction"] = seconds.value("prediction", 0.0) + timer.ElapsedSeconds();
    }
    depths[i] = stereo_->Reconstruct(r, &summaries[i], prediction.empty() ? nullptr : &prediction);
    for (const auto& [stage, s] : summaries[i].seconds)
      seconds[stage] = seconds.value(stage, 0.0) + s;
    if (!summaries[i].warning.empty()) {
      result.warnings.push_back("frame " + std::to_string(frame) + ": " + summaries[i].warning);
    }
  }

  // Depth-ordering tests (depth_ordering.h): each reference map against the support maps
  // or, with several reference views, against the others as the stereo made them.
  std::vector<FreeSpaceSummary> free_space(n);
  std::vector<OcclusionSummary> occluded(n), surface_hidden(n);
  if (options_.DepthOrdering()) {
    result.unchecked = depths;  // deep copies: depths[i] is edited in place
    for (DepthMap& map : result.unchecked) {
      map.depth_m = map.depth_m.clone();
      map.confidence = map.confidence.clone();
    }
    Timer timer;
    for (size_t i = 0; i < n; ++i) {
      std::vector<const DepthMap*> others = support_pointers;
      if (!support_) {
        for (size_t o = 0; o < n; ++o) {
          if (o != i) others.push_back(&result.unchecked[o]);
        }
      }
      if (options_.free_space_check) {
        free_space[i] = CheckFreeSpace(options_.free_space, others, &depths[i]);
      }
      if (options_.occlusion_check) {
        occluded[i] = CheckOcclusion(options_.occlusion, others, &depths[i]);
      }
      summaries[i].valid_pixels -= free_space[i].dropped_pixels + occluded[i].dropped_pixels;
      if (options_.surface_occlusion_check) {
        OcclusionOptions surface = options_.occlusion;
        surface.min_gap_m = options_.surface_occlusion_min_gap_m;
        const cv::Mat count =
            CountOccludingViews(surface, depths[i].camera, depths[i].depth_m, others);
        depths[i].hidden = count >= options_.surface_occlusion_min_views;
        // A pixel on its own view's outer layer stays: a strand in front of it in another
        // view hides it from that view, not from this one.
        if (options_.surface_occlusion_own_gap_m > 0) {
          depths[i].hidden &=
              BehindOwnEnvelope(depths[i].depth_m, options_.surface_occlusion_own_gap_m);
        }
        surface_hidden[i].checked_pixels = summaries[i].valid_pixels;
        surface_hidden[i].dropped_pixels = cv::countNonZero(depths[i].hidden);
      }
    }
    seconds["free_space"] = timer.ElapsedSeconds();
  }

  // 3D strand directions of the checked maps, from averaged fields of every view.
  std::vector<StrandDirectionSummary> direction_summaries(n);
  std::vector<OrientationField> fields;  // level 0 of every view, averaged for the directions
  if (options_.directions) {
    Timer timer;
    for (const OrientationPyramid& pyramid : stereo_->pyramids()) {
      fields.push_back(SmoothOrientationField(pyramid.levels[0],
                                              options_.direction_smoothing_sigma_px,
                                              SmoothedConfidence::kCoherence));
    }
    for (size_t i = 0; i < n; ++i) {
      result.directions.push_back(EstimateStrandDirections(rig_.cameras, fields, references_[i],
                                                           depths[i].depth_m, options_.direction,
                                                           &direction_summaries[i]));
    }
    seconds["directions"] = timer.ElapsedSeconds();
  }
  LineFusionSummary fusion;
  if (options_.directions) {
    Timer timer;
    std::vector<LineMap> maps;
    for (size_t i = 0; i < n; ++i) {
      maps.push_back({rig_.cameras[references_[i]], depths[i].depth_m,
                      result.directions[i].direction, result.directions[i].confidence});
    }
    result.points = n == 1 ? PointsOfMap(maps[0], references_[0])
                           : FuseLineMaps(options_.fusion, maps, &fusion);
    seconds["points"] = timer.ElapsedSeconds();
  }

  json views = json::object();
  for (size_t i = 0; i < n; ++i) {
    const int r = references_[i];
    const FrameStereoSummary& summary = summaries[i];
    if (options_.save_orientation) {
      const OrientationPyramid& pyramid = stereo_->pyramids()[r];
      const double sigma = options_.orientation_output_smoothing_sigma_px;
      std::vector<OrientationField> levels;
      for (int l = 0; l < pyramid.num_levels(); ++l) {
        if (l == 0 && sigma > 0 && !fields.empty() &&
            sigma == options_.direction_smoothing_sigma_px) {
          levels.push_back(fields[r]);  // the same average, made for the directions
          continue;
        }
        levels.push_back(sigma > 0 ? SmoothOrientationField(pyramid.levels[l], sigma,
                                                            SmoothedConfidence::kCoherence)
                                   : pyramid.levels[l]);
      }
      result.orientation.push_back(std::move(levels));
    }
    views[rig_.cameras[r].name] = {
        {"hair_pixels", summary.hair_pixels},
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
        {"support_dropped_pixels", summary.view_support.dropped_pixels},
        {"support_outside_mask_pixels", summary.view_support.outside_mask_pixels},
        {"free_space_dropped_pixels", free_space[i].dropped_pixels},
        {"occlusion_dropped_pixels", occluded[i].dropped_pixels},
        {"occlusion_widened_pixels", widened[i]},
        {"surface_hidden_pixels", surface_hidden[i].dropped_pixels}};
    if (options_.directions) {
      const StrandDirectionSummary& d = direction_summaries[i];
      views[rig_.cameras[r].name]["direction_pixels"] = d.direction_pixels;
      views[rig_.cameras[r].name]["direction_too_few_views_pixels"] = d.too_few_views;
      views[rig_.cameras[r].name]["direction_low_confidence_pixels"] = d.low_confidence;
    }
    if (!fusion.views.empty()) {
      views[rig_.cameras[r].name]["fusion_kept_pixels"] = fusion.views[i].kept_pixels;
      views[rig_.cameras[r].name]["fusion_rejected_pixels"] = fusion.views[i].rejected_pixels;
    }
  }
  result.depth = std::move(depths);

  // The per-frame surface: the union of the reference views' depth meshes (of their outer
  // layer with the surface occlusion check).
  Timer mesh_timer;
  for (const DepthMap& depth : result.depth) {
    PolyData part = DepthMapToMesh(mesh_options_, OuterLayer(depth));
    const int offset = static_cast<int>(result.mesh.points.size());
    if (result.mesh.points.empty()) {
      result.mesh = std::move(part);
      continue;
    }
    for (auto& t : part.triangles) {
      result.mesh.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
    }
    result.mesh.points.insert(result.mesh.points.end(), part.points.begin(), part.points.end());
    for (auto& array : result.mesh.point_arrays) {
      const PointArray* other = part.FindArray(array.name);
      if (other != nullptr) {
        array.values.insert(array.values.end(), other->values.begin(), other->values.end());
      }
    }
  }
  result.mesh.field_values = {{"frame", frame}, {"time_s", frame / rig_.frame_rate_hz}};
  seconds["mesh"] = mesh_timer.ElapsedSeconds();
  result.figures = {{"seconds", seconds},
                    {"views", views},
                    {"mesh_vertices", result.mesh.points.size()},
                    {"points", result.points.size()},
                    {"mesh_triangles", result.mesh.triangles.size()}};
  if (support_) result.figures["support_solved"] = support_solved;
  result.frames = std::move(set);
  return result;
}

FrameState FramePipeline::NextState(const FrameResult& result) const {
  FrameState state;
  state.frame = result.frame;
  state.images = result.frames.images;
  const std::vector<DepthMap>& source = options_.DepthOrdering() ? result.unchecked : result.depth;
  for (const DepthMap& map : source) state.prediction_depth_m.push_back(map.depth_m);
  state.support_depth_m.resize(rig_.cameras.size());
  size_t m = 0;
  for (size_t c = 0; c < rig_.cameras.size() && !result.support.empty(); ++c) {
    if (static_cast<int>(c) != references_[0])
      state.support_depth_m[c] = result.support[m++].depth_m;
  }
  return state;
}

}  // namespace hair4d
