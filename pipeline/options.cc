#include "pipeline/options.h"

#include <cmath>
#include <cstdio>

#include "core/util/error.h"

namespace hair4d {
namespace {

std::string NumberText(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%g", value);
  return text;
}

// --depth-range-m MIN:MAX (metres; empty = from the masks' visual hull).
OptionTable::Entry DepthRangeEntry(std::optional<DepthRange>* range) {
  OptionTable::Entry e;
  e.name = "depth_range_m";
  e.help = "Depth range MIN:MAX of the labels, metres (default: the masks' visual hull)";
  e.field = "FrameStereoOptions.depth_range";
  e.value_name = "MIN:MAX";
  e.set = [range](const std::string& text) {
    const size_t colon = text.find(':');
    char* end = nullptr;
    const double a = colon == std::string::npos ? NAN : std::strtod(text.c_str(), &end);
    const bool a_ok = colon != std::string::npos && end == text.c_str() + colon;
    const std::string rest = colon == std::string::npos ? "" : text.substr(colon + 1);
    const double b = std::strtod(rest.c_str(), &end);
    if (!a_ok || rest.empty() || end != rest.c_str() + rest.size()) {
      ThrowBadValue("--depth-range-m", text, "MIN:MAX in metres");
    }
    *range = DepthRange{a, b};
  };
  e.get = [range]() -> nlohmann::json {
    if (!*range) return nullptr;
    return NumberText((*range)->depth_min_m) + ":" + NumberText((*range)->depth_max_m);
  };
  return e;
}

// --view-support-max-cost C and --view-support-mask-only (the optional's two states).
void AddViewSupportCost(ViewSupportOptions* options, OptionTable* table) {
  OptionTable::Entry cost;
  cost.name = "view_support_max_cost";
  cost.help = "Largest per-view orientation cost that counts as support, cost units, (0, 2]";
  cost.field = "ViewSupportOptions.max_view_cost";
  cost.value_name = "C";
  cost.set = [options](const std::string& text) {
    char* end = nullptr;
    const double value = std::strtod(text.c_str(), &end);
    if (text.empty() || end != text.c_str() + text.size()) {
      ThrowBadValue("--view-support-max-cost", text, "a number");
    }
    options->max_view_cost = value;
  };
  cost.get = [options]() -> nlohmann::json {
    return options->max_view_cost ? nlohmann::json(*options->max_view_cost) : nullptr;
  };
  table->Custom(cost);
  OptionTable::Entry mask_only;
  mask_only.name = "view_support_mask_only";
  mask_only.help = "View support from the masks alone (no cost threshold)";
  mask_only.is_flag = true;
  mask_only.set_flag = [options] { options->max_view_cost.reset(); };
  mask_only.get = [options] { return nlohmann::json(!options->max_view_cost.has_value()); };
  table->Custom(mask_only);
}

}  // namespace

void ReconstructOptions::Validate() const {
  stereo.Validate();
  if (key_frame_interval < 0) {
    throw OptionsError("ReconstructOptions.key_frame_interval",
                       std::to_string(key_frame_interval) + " must be >= 0");
  }
  const double sigma = orientation_output_smoothing_sigma_px;
  if (!(sigma == 0 || (sigma >= 0.5 && sigma <= 16))) {
    throw OptionsError("ReconstructOptions.orientation_output_smoothing_sigma_px",
                       NumberText(sigma) + " must be 0 (off) or in [0.5, 16]");
  }
  const double direction_sigma = direction_smoothing_sigma_px;
  if (!(direction_sigma >= 0.5 && direction_sigma <= 16)) {
    throw OptionsError("ReconstructOptions.direction_smoothing_sigma_px",
                       NumberText(direction_sigma) + " must be in [0.5, 16]");
  }
  direction.Validate();
  fusion.Validate();
  warp.Validate();
  free_space.Validate();
  occlusion.Validate();
  if (!(surface_occlusion_min_views >= 1 && surface_occlusion_min_views <= 16)) {
    throw OptionsError("ReconstructOptions.surface_occlusion_min_views",
                       std::to_string(surface_occlusion_min_views) + " must be in [1, 16]");
  }
  if (!(surface_occlusion_min_gap_m > 0)) {
    throw OptionsError("ReconstructOptions.surface_occlusion_min_gap_m",
                       NumberText(surface_occlusion_min_gap_m) + " must be > 0");
  }
  if (!(surface_occlusion_own_gap_m >= 0)) {
    throw OptionsError("ReconstructOptions.surface_occlusion_own_gap_m",
                       NumberText(surface_occlusion_own_gap_m) + " must be >= 0");
  }
  support.Validate();
}

void TrackOptions::Validate() const {
  tracker.Validate();
  filter.Validate();
  samples.Validate();
  tracks.Validate();
  head.Validate();
  if (!(anchor_refresh >= 0 && anchor_refresh <= 1)) {
    throw OptionsError("TrackOptions.anchor_refresh",
                       NumberText(anchor_refresh) + " must be in [0, 1]");
  }
}

ReconstructOptions PipelineOptions::ReconstructWithThreads() const {
  ReconstructOptions o = reconstruct;
  FrameStereoOptions& s = o.stereo;
  s.filter_bank.num_threads = s.orientation_cost.num_threads = s.ncc_cost.num_threads =
      s.aggregation.num_threads = s.label_range.num_threads = o.direction.num_threads = num_threads;
  return o;
}

TrackOptions PipelineOptions::TrackWithThreads() const {
  TrackOptions o = track;
  o.tracker.fit.num_threads = num_threads;
  o.head.num_threads = num_threads;
  if (!head_pose_file.empty()) o.head_pose = false;  // the given poses replace the head stage
  return o;
}

void PipelineOptions::Validate() const {
  if (num_threads < 1 || num_threads > 64) {
    throw OptionsError("PipelineOptions.num_threads",
                       std::to_string(num_threads) + " must be in [1, 64]");
  }
  ReconstructWithThreads().Validate();
  TrackWithThreads().Validate();
  strand_tracker.Validate();
}

namespace {

void AddThreadOption(PipelineOptions* options, OptionTable* table) {
  table->Int("threads", &options->num_threads, "PipelineOptions.num_threads",
             "Worker threads of every stage, [1, 64]");
}

void AddReconstructOptions(PipelineOptions* options, OptionTable* t) {
  ReconstructOptions& r = options->reconstruct;
  FrameStereoOptions& s = r.stereo;
  t->String("reference", &r.reference,
            "Reference camera whose depth map is computed (default: the first in rig.json)");
  t->Flag("all_references", &r.all_references, "Compute a depth map for every camera as reference");
  t->Flag("save_orientation", &r.save_orientation,
          "Also write orientation fields: orientation/<cam>/<frame>.exr (+ _l1, _l2 levels) and a "
          "colour preview .png (hue = orientation, brightness = confidence)");
  t->Double("orientation_output_smoothing_sigma_px", &r.orientation_output_smoothing_sigma_px,
            "ReconstructOptions.orientation_output_smoothing_sigma_px",
            "Sigma of the average applied to the fields --save-orientation writes (confidence = "
            "coherence), px; 0 = the matching field, else [0.5, 16]");
  t->NegatedFlag("directions", &r.directions,
                 "Do not solve 3D strand directions (direction/<cam>/<frame>.exr)");
  t->Double("direction_smoothing_sigma_px", &r.direction_smoothing_sigma_px,
            "ReconstructOptions.direction_smoothing_sigma_px",
            "Sigma of the average on the fields 3D directions are solved from, px, [0.5, 16]");
  t->Double("direction_max_residual_deg", &r.direction.max_residual_deg,
            "StrandDirectionOptions.max_residual_deg",
            "A view this far off the other views' 3D direction is left out, degrees, (0, 90]");
  t->Double("fusion_max_reprojection_px", &r.fusion.max_reprojection_px,
            "LineConsistencyOptions.max_reprojection_px",
            "With --all-references, fused points: round trip through the other view, px, (0, 10]");
  t->Double("fusion_max_relative_depth", &r.fusion.max_relative_depth,
            "LineConsistencyOptions.max_relative_depth",
            "Fused points: depth difference in the other view, share of its depth, (0, 0.5]");
  t->Double("fusion_max_angle_deg", &r.fusion.max_angle_deg, "LineConsistencyOptions.max_angle_deg",
            "Fused points: angle between the two views' directions, degrees, (0, 90]");
  t->Int("fusion_min_views", &r.fusion.min_agreeing_views,
         "LineConsistencyOptions.min_agreeing_views",
         "Fused points: other views that must agree with a pixel, [1, 16]");
  // The data term.
  t->Choice("data_term", &s.data_term,
            {{"orientation", DataTerm::kOrientation},
             {"ncc", DataTerm::kColorNcc},
             {"blend", DataTerm::kBlend}},
            "Matching cost: orientation (Luo et al. 2012), colour ncc, or their blend");
  t->Double("ncc_weight", &s.ncc_weight, "FrameStereoOptions.ncc_weight",
            "Weight w of the colour NCC in the blend, [0, 1]");
  t->Int("ncc_window_radius_px", &s.ncc_cost.window_radius_px, "NccCostOptions.window_radius_px",
         "Half-size r of the NCC window ((2r+1)^2 px), [1, 15]");
  t->Choice("aggregation_method", &s.aggregation.method,
            {{"guided", AggregationMethod::kGuided},
             {"box", AggregationMethod::kBox},
             {"none", AggregationMethod::kNone}},
            "Cost aggregation");
  t->Int("aggregation_radius_px", &s.aggregation.radius_px, "AggregationOptions.radius_px",
         "Aggregation box half-size r ((2r+1)^2 px), [1, 64]");
  t->Double("epipolar_eta", &s.orientation_cost.epipolar_eta, "OrientationCostOptions.epipolar_eta",
            "Eta of the orientation cost's epipolar-transversality weight, [0, 10]");
  // Orientation fields.
  OptionTable::Entry levels;
  levels.name = "orientation_levels";
  levels.help = "Orientation pyramid levels, each weighted equally in the cost, [1, 8]";
  levels.field = "OrientationFieldOptions.num_levels";
  levels.value_name = "N";
  levels.set = [stereo = &s](const std::string& text) {
    char* end = nullptr;
    const long n = std::strtol(text.c_str(), &end, 10);
    if (text.empty() || end != text.c_str() + text.size() || n < 0 || n > 64) {
      ThrowBadValue("--orientation-levels", text, "an integer in [1, 8]");
    }
    stereo->orientation.num_levels = static_cast<int>(n);
    stereo->orientation_cost.level_weights.assign(static_cast<size_t>(n), 1.0);
  };
  levels.get = [stereo = &s] { return nlohmann::json(stereo->orientation.num_levels); };
  t->Custom(levels);
  t->Int("num_orientations", &s.filter_bank.num_orientations, "FilterBankOptions.num_orientations",
         "Filter orientations, [4, 1024]");
  t->Double("orientation_smoothing_sigma_px", &s.orientation.smoothing_sigma_px,
            "OrientationFieldOptions.smoothing_sigma_px",
            "Sigma of a Gaussian average of the orientation field over the hair mask before "
            "matching, px; 0 = off, else [0.5, 16]");
  // Labels and optimisation.
  t->Int("max_labels", &s.label_range.max_labels, "LabelRangeOptions.max_labels",
         "Cap on the depth labels N_d, [2, 1024]");
  t->Custom(DepthRangeEntry(&s.depth_range));
  t->Choice("optimizer", &s.optimizer,
            {{"mrf", Optimizer::kMrf}, {"wta", Optimizer::kWinnerTakeAll}},
            "mrf (alpha-expansion graph cuts) or wta (winner-take-all)");
  t->Double("mrf_lambda", &s.mrf.lambda, "MrfOptions.lambda", "MRF smoothness weight, >= 0");
  t->NegatedFlag("refine", &s.refine, "Skip sub-pixel refinement (integer labels)");
  // Label propagation.
  t->NegatedFlag("propagation", &r.propagation,
                 "Search the full label range in every frame (default: a band around frame t-1's "
                 "depth warped by optical flow)");
  t->Double("max_speed_m_per_s", &s.propagation.max_speed_m_per_s,
            "LabelPropagationOptions.max_speed_m_per_s",
            "Fastest hair motion the propagation band covers, m/s, > 0");
  t->Double("temporal_weight", &s.propagation.temporal_weight,
            "LabelPropagationOptions.temporal_weight",
            "Weight of the temporal data term per label from the prediction, >= 0");
  t->Int("key_frame_interval", &r.key_frame_interval, "ReconstructOptions.key_frame_interval",
         "Full label range every N frames (frame % N == 0); 0 = first frame only");
  t->NegatedFlag("flow", &r.warp.use_flow,
                 "Propagate the previous depth at the same pixel (no optical flow)");
  // Clean-up: view support and depth ordering.
  t->Flag("view_support", &s.view_support.enabled,
          "Drop pixels no other view's mask and orientation support");
  AddViewSupportCost(&s.view_support, t);
  t->Int("view_support_min_views", &s.view_support.min_views, "ViewSupportOptions.min_views",
         "Supporting views a pixel needs, [1, 16]");
  t->NegatedFlag("free_space_check", &r.free_space_check,
                 "Keep pixels that lie in front of the surface another view sees (default: drop "
                 "them)");
  t->Double("free_space_min_gap_m", &r.free_space.min_gap_m, "FreeSpaceOptions.min_gap_m",
            "A pixel violates another view's free space this far in front of its surface, m, > 0");
  t->Int("free_space_min_views", &r.free_space.min_violated_views,
         "FreeSpaceOptions.min_violated_views",
         "Other views whose free space a pixel must violate to be dropped, [1, 16]");
  t->NegatedFlag("occlusion_widening", &r.occlusion_widening,
                 "Do not widen the band of predictions that other views' surfaces hide");
  t->Flag("occlusion_check", &r.occlusion_check,
          "Drop pixels that other views' surfaces hide (--occlusion-min-gap-m in front)");
  t->Double("occlusion_min_gap_m", &r.occlusion.min_gap_m, "OcclusionOptions.min_gap_m",
            "Another view's point hides a pixel this far in front of its depth, m, > 0");
  t->Int("occlusion_min_views", &r.occlusion.min_views, "OcclusionOptions.min_views",
         "Hiding views a pixel needs for either occlusion test, [1, 16]");
  t->NegatedFlag("surface_occlusion_check", &r.surface_occlusion_check,
                 "Mesh every depth pixel, also those other views' surfaces hide (default: "
                 "the mesh and the tracker's template are the outer layer)");
  t->Int("surface_occlusion_min_views", &r.surface_occlusion_min_views,
         "ReconstructOptions.surface_occlusion_min_views",
         "Hiding views that leave a depth pixel out of the mesh, [1, 16]");
  t->Double("surface_occlusion_min_gap_m", &r.surface_occlusion_min_gap_m,
            "ReconstructOptions.surface_occlusion_min_gap_m",
            "How far in front of a depth pixel another view's surface leaves it out of the "
            "mesh, m, > 0");
  t->Double("surface_occlusion_own_gap_m", &r.surface_occlusion_own_gap_m,
            "ReconstructOptions.surface_occlusion_own_gap_m",
            "How far behind its own map's near envelope (20 px) a hidden depth pixel must "
            "also lie to be left out of the mesh, m, >= 0 (0: the other views alone)");
  t->Int("support_level", &r.support.level, "SupportMapOptions.level",
         "Support maps of the depth-ordering tests at 1/2^level resolution, [0, 3]");
  t->Int("support_interval", &r.support.solve_interval, "SupportMapOptions.solve_interval",
         "With propagation, solve each support map every K frames and carry it forward by "
         "optical flow in between, [1, 64]");
}

void AddTrackOptions(PipelineOptions* options, OptionTable* t) {
  TrackOptions& k = options->track;
  SequenceTrackerOptions& s = k.tracker;
  t->Double("node_spacing_m", &s.fit.graph.node_spacing_m, "DeformationGraphOptions.node_spacing_m",
            "Deformation-graph node spacing, m, > 0");
  t->Double("template_edge_m", &s.template_options.edge_m, "TemplateOptions.edge_m",
            "Template edge length, m, > 0");
  t->Int("fit_stride", &s.fit.fit_vertex_stride, "NonRigidFitOptions.fit_vertex_stride",
         "Every n-th matched template vertex is a depth residual of the graph fit, [1, 16]");
  t->Int("tracked_stages", &s.tracked_stages, "SequenceTrackerOptions.tracked_stages",
         "Stiffness stages of a fit from the last frame: the last n of 3, [1, 3]");
  t->Double("detail_smoothing", &s.detail_smoothing, "SequenceTrackerOptions.detail_smoothing",
            "Share of a frame's own detail step in the running detail offset, (0, 1]");
  t->Double("unmatched_margin", &s.keyframe_unmatched_margin,
            "SequenceTrackerOptions.keyframe_unmatched_margin",
            "A key-frame starts above max(0.35, the last key-frame's unmatched share + this), "
            "[0, 1]");
  t->Double("ray_weight", &s.fit.ray_weight, "NonRigidFitOptions.ray_weight",
            "Weight of a viewing ray against a depth sample's point-to-plane term, >= 0");
  t->NegatedFlag("head_pose", &k.head_pose,
                 "No head pose beside the hair (OUT/head/; hair4d head OUT adds it later)");
  t->Flag("head_prior", &s.head_prior,
          "Move the prediction by the head's motion since the last frame (the head pose)");
  t->Double("head_anchor_weight", &s.head_anchor_weight,
            "SequenceTrackerOptions.head_anchor_weight",
            "Pull of the upper hair toward the head's rigid motion since the template's frame "
            "(the head pose; with --no-head-pose, OUT/head/ where it exists), per anchored "
            "vertex, >= 0, 0 = off");
  t->NegatedFlag("head_anchor_along_surface", &s.head_anchor_along_surface,
                 "The head anchor pulls in depth too, not only along the surface");
  t->Double("head_anchor_smoothing", &s.head_anchor_smoothing,
            "SequenceTrackerOptions.head_anchor_smoothing",
            "Share of each frame's head pose the anchor's constant-velocity filter takes, "
            "(0, 1], 1 = the raw poses");
  t->Double("head_anchor_gate_m", &s.head_anchor_gate_m,
            "SequenceTrackerOptions.head_anchor_gate_m",
            "No head anchor in a frame whose image tracks lie farther from its targets (median), "
            "m, > 0");
  t->Double("head_anchor_loss_m", &s.fit.anchor_loss_m, "NonRigidFitOptions.anchor_loss_m",
            "Huber scale of the head anchor's pull, m, >= 0, 0 = plain least squares");
  t->Flag("tps_prior", &s.tps_prior.enabled,
          "Move each tracked frame's initial guess by a thin-plate spline through the "
          "triangulated image tracks");
  t->Double("tps_regularisation_m", &s.tps_prior.regularisation_m,
            "TpsPriorOptions.regularisation_m",
            "The thin-plate spline's smoothing, m (kernel units); 0 = interpolate, >= 0");
  t->Double("tps_radius_m", &s.tps_prior.radius_m, "TpsPriorOptions.radius_m",
            "Graph nodes farther than this from every triangulated track keep the prediction, "
            "m, > 0");
  t->Int("tps_max_control_points", &s.tps_prior.max_control_points,
         "TpsPriorOptions.max_control_points",
         "Triangulated tracks in the thin-plate spline's solve, [4, 4000]");
  t->Int("filter_radius_frames", &k.filter.radius_frames, "TrajectoryFilterOptions.radius_frames",
         "Trajectory de-noising half-window, frames; 0 = off, up to 10");
  t->Double("filter_sigma_time_frames", &k.filter.sigma_time_frames,
            "TrajectoryFilterOptions.sigma_time_frames",
            "Trajectory de-noising time kernel's sigma, frames, > 0");
  t->Double("filter_sigma_range_m", &k.filter.sigma_range_m,
            "TrajectoryFilterOptions.sigma_range_m",
            "Trajectory de-noising range kernel's sigma on the deviation from constant velocity, "
            "m, > 0");
  t->Int("sample_stride_px", &k.samples.stride_px, "DepthSampleOptions.stride_px",
         "Depth pixels used as fitting targets: every n-th in x and y, [1, 16]");
  t->NegatedFlag("image_tracks", &k.image_tracks,
                 "Fit to the depth samples only: no viewing rays from image tracks");
  t->NegatedFlag("key_anchor", &k.key_anchor,
                 "Chain image tracks frame to frame only: no re-track from an anchor frame");
  t->Int("ray_stride", &k.tracks.vertex_stride, "ImageTrackOptions.vertex_stride",
         "Image tracks of every n-th template vertex, [1, 64]");
  t->Int("track_window_px", &k.tracks.window_px, "ImageTrackOptions.window_px",
         "Lucas-Kanade window of the image tracks, px, odd, [5, 63]");
  t->Double("track_forward_backward_px", &k.tracks.max_forward_backward_px,
            "ImageTrackOptions.max_forward_backward_px",
            "Drop an image track that tracked back lands farther from its start, px, > 0");
  t->Double("track_window_per_noise", &k.tracks.window_per_noise_grey,
            "ImageTrackOptions.window_per_noise_grey",
            "Image-track window growth per grey level of coarse image noise above the floor, "
            "px; 0 = fixed, >= 0");
  t->Double("track_noise_floor", &k.tracks.window_noise_floor_grey,
            "ImageTrackOptions.window_noise_floor_grey",
            "Coarse image noise up to which the image-track window keeps its size, grey "
            "levels, >= 0");
  t->Int("track_max_window_px", &k.tracks.max_window_px, "ImageTrackOptions.max_window_px",
         "Largest image-track window the noise may grow it to, px, odd, [window, 63]");
  t->Double("key_agreement_px", &k.tracks.max_key_disagreement_px,
            "ImageTrackOptions.max_key_disagreement_px",
            "Keep a re-track from the anchor frame that lands this close to the chained track, "
            "px, > 0");
  t->Double("multiview_px", &k.tracks.max_multiview_px, "ImageTrackOptions.max_multiview_px",
            "Drop image tracks whose rays from different views miss each other by more, px; "
            "0 = keep all");
  t->Double("anchor_refresh", &k.anchor_refresh, "TrackOptions.anchor_refresh",
            "Move the anchor frame when fewer than this share of rays re-track from it; 0 = "
            "never, [0, 1]");
  t->Flag("template_all_views", &k.template_all_views,
          "With several reference views: the template from all their meshes");
}

// The flags of the release before one name per knob (README, "Renamed options").
void AddDeprecatedReconstructOptions(PipelineOptions* options, OptionTable* t) {
  t->Alias("--ncc-radius", "ncc_window_radius_px");
  t->Alias("--aggregation", "aggregation_method");
  t->Alias("--aggregation-radius", "aggregation_radius_px");
  t->Alias("--levels", "orientation_levels");
  t->Alias("--orientation-smoothing", "orientation_smoothing_sigma_px");
  t->Alias("--orientation-output-smoothing", "orientation_output_smoothing_sigma_px");
  t->Alias("--orientations", "num_orientations");
  t->Alias("--depth-range", "depth_range_m");
  t->Alias("--lambda", "mrf_lambda");
  t->Alias("--max-speed", "max_speed_m_per_s");
  // Millimetres, 0 = off.
  ReconstructOptions& r = options->reconstruct;
  auto millimetres = [](const std::string& flag, const std::string& text) {
    char* end = nullptr;
    const double mm = std::strtod(text.c_str(), &end);
    if (text.empty() || end != text.c_str() + text.size() || !(mm >= 0)) {
      ThrowBadValue(flag, text, "a number of millimetres >= 0");
    }
    return mm;
  };
  t->AddDeprecated({"--free-space-check", "--free-space-min-gap-m M, or --no-free-space-check",
                    [r = &r, millimetres](const std::string& text) {
                      const double mm = millimetres("--free-space-check", text);
                      r->free_space_check = mm > 0;
                      if (mm > 0) r->free_space.min_gap_m = 1e-3 * mm;
                    }});
  t->AddDeprecated({"--occlusion-research", "--occlusion-min-gap-m M, or --no-occlusion-widening",
                    [r = &r, millimetres](const std::string& text) {
                      const double mm = millimetres("--occlusion-research", text);
                      r->occlusion_widening = mm > 0;
                      if (mm > 0) r->occlusion.min_gap_m = 1e-3 * mm;
                    }});
}

void AddStrandOptions(PipelineOptions* options, OptionTable* t, bool with_switch) {
  StrandTrackerOptions& o = options->strand_tracker;
  StrandTracingOptions& r = o.tracing;
  if (with_switch) {
    t->NegatedFlag("strands", &options->strands,
                   "No strands/ (hair4d strands OUT adds them later)");
  }
  t->NegatedFlag("usd", &options->strands_usd,
                 "No strands/strands.usd at the end (hair4d export-usd OUT writes it later)");
  t->Double("strand_support_radius_m", &r.support_radius_m, "StrandTracingOptions.support_radius_m",
            "Radius of the oriented points that support a tracing step, m, (0, 0.02]");
  t->Double("strand_spacing_m", &r.cover_radius_m, "StrandTracingOptions.cover_radius_m",
            "Closest spacing of two strands running the same way, m, (0, 0.02]");
  t->Double("strand_min_length_m", &r.min_length_m, "StrandTracingOptions.min_length_m",
            "Traced pieces shorter than this are dropped, m, [0, 1]");
  t->Double("strand_link_gap_m", &r.link_max_gap_m, "StrandTracingOptions.link_max_gap_m",
            "Largest gap between two strand ends that linking bridges, m, [0, 0.05]");
  t->Double("strand_link_angle_deg", &r.link_max_angle_deg,
            "StrandTracingOptions.link_max_angle_deg",
            "Largest bend across a link, degrees, (0, 90]");
  t->Double("strand_refine_rate", &o.refine_rate, "StrandTrackerOptions.refine_rate",
            "Share of the pull toward a frame's points applied per frame, (0, 1]");
  t->Double("strand_min_support", &o.min_support_share, "StrandTrackerOptions.min_support_share",
            "Supported share of its points below which a strand turns inactive, [0, 1]");
  t->Int("strand_retire_frames", &o.retire_after_frames, "StrandTrackerOptions.retire_after_frames",
         "Frames in a row without support after which a strand turns inactive for good, >= 1");
  t->Int("strand_forget_frames", &o.forget_after_frames, "StrandTrackerOptions.forget_after_frames",
         "Frames a retired strand stays in the files before it leaves; 0 = for ever, >= 0");
  t->Int("strand_keyframe_interval", &o.keyframe_interval, "StrandTrackerOptions.keyframe_interval",
         "Frames between searches for new strands; 0 = first frame only, >= 0");
}

void AddHeadOptions(PipelineOptions* options, OptionTable* t) {
  HeadTrackerOptions& h = options->track.head;
  t->Int("head_particles", &h.particles, "HeadTrackerOptions.particles",
         "Particles of the head-pose filter, [16, 20000]");
  t->Double("head_position_sigma_m", &h.position_sigma_m, "HeadTrackerOptions.position_sigma_m",
            "Change of the head centre's velocity per frame and axis, m, > 0");
  t->Double("head_rotation_sigma_rad", &h.rotation_sigma_rad,
            "HeadTrackerOptions.rotation_sigma_rad",
            "Change of the head's angular velocity per frame and axis, rad, > 0");
  t->Double("head_resample_ess", &h.resample_ess_share, "HeadTrackerOptions.resample_ess_share",
            "Resample when the effective sample size falls below this share, (0, 1]");
  t->Int("head_samples", &h.appearance_points, "HeadTrackerOptions.appearance_points",
         "Appearance samples of the head proxy taken at an anchor frame, [50, 20000]");
  t->Int("head_layers", &h.layers, "HeadTrackerOptions.layers",
         "Annealed weighting layers of the head-pose filter per frame, [1, 10]");
  t->Double("head_survival", &h.survival_share, "HeadTrackerOptions.survival_share",
            "Effective share of the particles the weighting keeps per frame, (0, 1)");
  t->Double("head_silhouette_weight", &h.silhouette_weight, "HeadTrackerOptions.silhouette_weight",
            "Weight of the hair-mask term beside the NCC, [0, 10]");
  t->Double("head_upper_share", &h.upper_share, "HeadTrackerOptions.upper_share",
            "Appearance samples from this upper share of the hair (near the roots), (0, 1]");
  t->Double("head_reanchor_share", &h.reanchor_share, "HeadTrackerOptions.reanchor_share",
            "Re-anchor when fewer of the samples face a camera that saw them, [0, 1]");
  t->Choice("head_centre", &h.centre,
            {{"auto", HeadCentre::kAuto},
             {"centroid", HeadCentre::kCentroid},
             {"sphere", HeadCentre::kSphere}},
            "Head frame's origin: the best sphere through the first frame's hair points where the "
            "hair fills its outline in the views, else their centroid (auto); or either always");
  t->Flag("head_mode_estimate", &h.mode_estimate,
          "Head pose of the heaviest particle instead of the weighted mean");
  t->Int("head_seed", &h.seed, "HeadTrackerOptions.seed",
         "Random seed of the head-pose filter, >= 0");
}

void AddDeprecatedTrackOptions(OptionTable* t) {
  t->Alias("--node-spacing", "node_spacing_m");
  t->Alias("--template-edge", "template_edge_m");
  t->Alias("--filter-radius", "filter_radius_frames");
  t->Alias("--sample-stride", "sample_stride_px");
}

}  // namespace

OptionTable MakeOptionTable(PipelineOptions* options, PipelineKnobs knobs) {
  OptionTable table;
  if (knobs == PipelineKnobs::kReconstruct || knobs == PipelineKnobs::kRun) {
    AddReconstructOptions(options, &table);
    AddDeprecatedReconstructOptions(options, &table);
  }
  if (knobs == PipelineKnobs::kTrack || knobs == PipelineKnobs::kRun) {
    AddTrackOptions(options, &table);
    AddDeprecatedTrackOptions(&table);
  }
  if (knobs == PipelineKnobs::kRun || knobs == PipelineKnobs::kStrands) {
    AddStrandOptions(options, &table, knobs == PipelineKnobs::kRun);
  }
  if (knobs == PipelineKnobs::kHead || knobs == PipelineKnobs::kTrack ||
      knobs == PipelineKnobs::kRun) {
    AddHeadOptions(options, &table);
  }
  AddThreadOption(options, &table);
  return table;
}

nlohmann::json OptionsJson(const PipelineOptions& options, PipelineKnobs knobs) {
  PipelineOptions copy = options;
  return MakeOptionTable(&copy, knobs).ToJson();
}

void ValidateOptions(const PipelineOptions& options, PipelineKnobs knobs) {
  PipelineOptions copy = options;
  MakeOptionTable(&copy, knobs).Validate([&options] { options.Validate(); });
}

}  // namespace hair4d
