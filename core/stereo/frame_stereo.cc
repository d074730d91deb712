#include "core/stereo/frame_stereo.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "core/util/error.h"
#include "core/util/statistics.h"

namespace hair4d {
namespace {

class StageClock {
 public:
  explicit StageClock(std::map<std::string, double>* seconds) : seconds_(seconds) {}
  void Lap(const std::string& stage) {
    const auto now = std::chrono::steady_clock::now();
    (*seconds_)[stage] += std::chrono::duration<double>(now - last_).count();
    last_ = now;
  }

 private:
  std::map<std::string, double>* seconds_;
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

DepthMap EmptyDepthMap(const Camera& camera, const DepthLabels& labels) {
  DepthMap map;
  map.camera = camera;
  map.labels = labels;
  map.depth_m = cv::Mat(camera.height, camera.width, CV_32F,
                        cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  map.confidence = cv::Mat::zeros(camera.height, camera.width, CV_32F);
  return map;
}

// "No refinement" ablation: integer labels, full curvature, the label's cost.
RefinedLabels IntegerLabels(const CostVolume& cost, const cv::Mat& labels, const cv::Mat& valid,
                            double full_curvature) {
  RefinedLabels out;
  out.labels = cv::Mat(labels.size(), CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  out.curvature = cv::Mat(labels.size(), CV_32F, cv::Scalar(full_curvature));
  out.cost = cv::Mat::zeros(labels.size(), CV_32F);
  for (int y = 0; y < labels.rows; ++y) {
    for (int x = 0; x < labels.cols; ++x) {
      const int k = labels.at<int>(y, x);
      if (valid.at<uchar>(y, x) == 0 || k < 0) continue;
      out.labels.at<float>(y, x) = static_cast<float>(k);
      out.cost.at<float>(y, x) = cost.at(k, y, x);
    }
  }
  return out;
}

}  // namespace

void MaskEstimateOptions::Validate() const {
  if (!(min_confidence > 0 && min_confidence < 1)) {
    throw OptionsError("MaskEstimateOptions.min_confidence",
                       std::to_string(min_confidence) + " must be in (0, 1)");
  }
  if (close_radius_px < 0 || close_radius_px > 32) {
    throw OptionsError("MaskEstimateOptions.close_radius_px",
                       std::to_string(close_radius_px) + " must be in [0, 32]");
  }
  if (min_component_pixels < 0) {
    throw OptionsError("MaskEstimateOptions.min_component_pixels",
                       std::to_string(min_component_pixels) + " must be >= 0");
  }
}

void BlendCosts(const CostVolume& ncc, float ncc_weight, CostVolume* orientation) {
  if (ncc.width() != orientation->width() || ncc.height() != orientation->height() ||
      ncc.num_labels() != orientation->num_labels()) {
    throw MismatchError("blended cost volumes", "the NCC and orientation volumes differ in size");
  }
  float* o = orientation->data();
  const float* n = ncc.data();
  const size_t count = orientation->slice_size() * orientation->num_labels();
  for (size_t i = 0; i < count; ++i) o[i] = (1.0f - ncc_weight) * o[i] + ncc_weight * n[i];
}

void FrameStereoOptions::Validate() const {
  filter_bank.Validate();
  orientation.Validate();
  label_range.Validate();
  if (depth_range &&
      !(depth_range->depth_min_m > 0 && depth_range->depth_max_m > depth_range->depth_min_m)) {
    throw OptionsError("FrameStereoOptions.depth_range",
                       std::to_string(depth_range->depth_min_m) + ":" +
                           std::to_string(depth_range->depth_max_m) +
                           " must satisfy 0 < min < max (metres)");
  }
  orientation_cost.Validate();
  ncc_cost.Validate();
  propagation.Validate();
  aggregation.Validate();
  mrf.Validate();
  if (!(edge_sigma_w > 0)) {
    throw OptionsError("FrameStereoOptions.edge_sigma_w",
                       std::to_string(edge_sigma_w) + " must be > 0");
  }
  refinement.Validate();
  cleanup.Validate();
  view_support.Validate();
  mask_estimate.Validate();
  if (!(ncc_weight >= 0 && ncc_weight <= 1)) {
    throw OptionsError("FrameStereoOptions.ncc_weight",
                       std::to_string(ncc_weight) + " must be in [0, 1]");
  }
  if (min_hair_pixels < 1) {
    throw OptionsError("FrameStereoOptions.min_hair_pixels",
                       std::to_string(min_hair_pixels) + " must be >= 1");
  }
}

cv::Mat EstimateHairMask(const OrientationField& field, const MaskEstimateOptions& options) {
  cv::Mat mask;
  cv::compare(field.confidence, options.min_confidence, mask, cv::CMP_GE);
  if (options.close_radius_px > 0) {
    const int d = 2 * options.close_radius_px + 1;
    cv::morphologyEx(mask, mask, cv::MORPH_CLOSE,
                     cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(d, d)));
  }
  if (options.min_component_pixels > 0) {
    cv::Mat components, stats, centroids;
    const int n = cv::connectedComponentsWithStats(mask, components, stats, centroids, 8, CV_32S);
    for (int y = 0; y < mask.rows; ++y) {
      for (int x = 0; x < mask.cols; ++x) {
        const int c = components.at<int>(y, x);
        if (c > 0 && c < n && stats.at<int>(c, cv::CC_STAT_AREA) < options.min_component_pixels) {
          mask.at<uchar>(y, x) = 0;
        }
      }
    }
  }
  return mask;
}

FrameStereo::FrameStereo(const Rig& rig, const FrameStereoOptions& options)
    : rig_(rig), options_(options), bank_(options.filter_bank) {
  options_.Validate();
}

void FrameStereo::SetFrame(const std::vector<cv::Mat>& images, const std::vector<cv::Mat>& masks) {
  if (images.size() != rig_.cameras.size() || (!masks.empty() && masks.size() != images.size())) {
    throw MismatchError("frame", std::to_string(images.size()) + " images and " +
                                     std::to_string(masks.size()) + " masks for a rig of " +
                                     std::to_string(rig_.cameras.size()) + " cameras");
  }
  const auto start = std::chrono::steady_clock::now();
  images_ = images;
  masks_.assign(images.size(), cv::Mat());
  mask_estimated_.assign(images.size(), false);
  pyramids_.assign(images.size(), OrientationPyramid{});
  for (size_t v = 0; v < images.size(); ++v) {
    const Camera& cam = rig_.cameras[v];
    if (images[v].cols != cam.width || images[v].rows != cam.height) {
      throw MismatchError("camera '" + cam.name + "'",
                          "image is " + std::to_string(images[v].cols) + "x" +
                              std::to_string(images[v].rows) + ", rig.json says " +
                              std::to_string(cam.width) + "x" + std::to_string(cam.height));
    }
    cv::Mat mask = masks.empty() ? cv::Mat() : masks[v];
    if (mask.empty()) {
      // The mask estimate thresholds the filter's own confidence, unsmoothed.
      OrientationFieldOptions unsmoothed = options_.orientation;
      unsmoothed.smoothing_sigma_px = 0.0;
      const OrientationField whole =
          ComputeOrientationField(images[v], cv::Mat(), bank_, unsmoothed);
      mask = EstimateHairMask(whole, options_.mask_estimate);
      mask_estimated_[v] = true;
    } else if (mask.size() != images[v].size()) {
      throw MismatchError("camera '" + cam.name + "'", "mask size differs from the image size");
    }
    masks_[v] = mask;
    pyramids_[v] = ComputeOrientationPyramid(images[v], mask, bank_, options_.orientation);
  }
  orientation_seconds_ =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void FrameStereo::SetFramePyramids(const std::vector<cv::Mat>& images,
                                   const std::vector<OrientationPyramid>& pyramids) {
  if (images.size() != rig_.cameras.size() || pyramids.size() != images.size()) {
    throw MismatchError("frame", std::to_string(images.size()) + " images and " +
                                     std::to_string(pyramids.size()) + " pyramids for a rig of " +
                                     std::to_string(rig_.cameras.size()) + " cameras");
  }
  for (size_t v = 0; v < images.size(); ++v) {
    const Camera& cam = rig_.cameras[v];
    const OrientationPyramid& pyramid = pyramids[v];
    if (images[v].cols != cam.width || images[v].rows != cam.height ||
        pyramid.num_levels() < options_.orientation.num_levels ||
        pyramid.levels[0].width() != cam.width || pyramid.levels[0].height() != cam.height) {
      throw MismatchError("camera '" + cam.name + "'",
                          "image and orientation pyramid must be " + std::to_string(cam.width) +
                              "x" + std::to_string(cam.height) + " with at least " +
                              std::to_string(options_.orientation.num_levels) + " levels");
    }
  }
  images_ = images;
  masks_.resize(images.size());
  mask_estimated_.assign(images.size(), false);
  pyramids_.resize(images.size());
  for (size_t v = 0; v < images.size(); ++v) {
    masks_[v] = pyramids[v].levels[0].mask;
    pyramids_[v].levels.assign(pyramids[v].levels.begin(),
                               pyramids[v].levels.begin() + options_.orientation.num_levels);
  }
  orientation_seconds_ = 0.0;
}

DepthMap FrameStereo::Reconstruct(int reference, FrameStereoSummary* summary_out,
                                  const DepthPrediction* prediction) const {
  FrameStereoSummary summary;
  StageClock clock(&summary.seconds);
  const Camera& camera = rig_.cameras[reference];
  summary.mask_estimated = mask_estimated_[reference];
  summary.hair_pixels = cv::countNonZero(masks_[reference]);
  auto finish_empty = [&](const std::string& why) {
    summary.no_hair = true;
    summary.warning = why;
    if (summary_out != nullptr) *summary_out = summary;
    return EmptyDepthMap(camera, DepthLabels{});
  };
  if (summary.hair_pixels < options_.min_hair_pixels) {
    return finish_empty("no hair in view: " + std::to_string(summary.hair_pixels) +
                        " mask pixels in camera '" + camera.name + "'");
  }

  // Labels.
  std::optional<DepthRange> range = options_.depth_range;
  if (!range) range = VisualHullDepthRange(rig_.cameras, masks_, reference, options_.label_range);
  clock.Lap("labels");
  if (!range) {
    return finish_empty("no hair in view: the masks of camera '" + camera.name +
                        "' and its neighbours share no visual hull");
  }
  summary.depth_range = *range;
  const DepthLabels labels = LabelsForRange(rig_.cameras, reference, *range, options_.label_range);
  summary.labels = labels.count;
  const OrientationField& field = pyramids_[reference].levels[0];

  // Label propagation: the MRF's band, and the band the cost is computed in (one
  // label wider, for the refinement's parabola through k − 1, k, k + 1).
  PredictedLabels predicted;
  LabelBand compute_band;
  if (prediction != nullptr && !prediction->empty()) {
    predicted =
        PredictLabels(*prediction, labels, field.mask, rig_.frame_rate_hz, options_.propagation);
    compute_band = WidenBand(predicted.band, 1, labels.count);
    summary.propagated = true;
    summary.predicted_pixels = predicted.predicted_pixels;
    summary.mean_band_labels = predicted.mean_band_labels;
    double entries = 0;
    int mask_pixels = 0;
    for (int y = 0; y < field.mask.rows; ++y) {
      const uchar* m = field.mask.ptr<uchar>(y);
      const int* lo = compute_band.lo.ptr<int>(y);
      const int* hi = compute_band.hi.ptr<int>(y);
      for (int x = 0; x < field.mask.cols; ++x) {
        if (!m[x]) continue;
        entries += hi[x] - lo[x] + 1;
        ++mask_pixels;
      }
    }
    summary.label_work_share =
        mask_pixels > 0 ? entries / (static_cast<double>(mask_pixels) * labels.count) : 1.0;
  }
  clock.Lap("labels");

  // Data term.
  MatchingCost cost;
  if (options_.data_term != DataTerm::kColorNcc) {
    cost = ComputeOrientationCost(rig_.cameras, pyramids_, reference, labels,
                                  options_.orientation_cost, compute_band);
  }
  if (options_.data_term == DataTerm::kColorNcc) {
    cost = ComputeNccCost(rig_.cameras, images_, masks_, reference, labels, options_.ncc_cost,
                          compute_band);
  } else if (options_.data_term == DataTerm::kBlend) {
    const MatchingCost ncc = ComputeNccCost(rig_.cameras, images_, masks_, reference, labels,
                                            options_.ncc_cost, compute_band);
    BlendCosts(ncc.volume, static_cast<float>(options_.ncc_weight), &cost.volume);
  }
  clock.Lap("cost");

  // Aggregation, guided by the reference orientation field.
  AggregateCost(field.re, field.im, cost.valid, options_.aggregation, &cost.volume, compute_band);
  clock.Lap("aggregation");

  // Temporal data term λ_t·min(|k − k̂|, τ_t) over each predicted pixel's band.
  const LabelPropagationOptions& propagation = options_.propagation;
  if (summary.propagated && propagation.temporal_weight > 0) {
    const float weight = static_cast<float>(propagation.temporal_weight);
    const float tau = static_cast<float>(propagation.temporal_truncation_labels);
    for (int y = 0; y < field.mask.rows; ++y) {
      const uchar* m = cost.valid.ptr<uchar>(y);
      const float* k_hat = predicted.label.ptr<float>(y);
      const int* lo = compute_band.lo.ptr<int>(y);
      const int* hi = compute_band.hi.ptr<int>(y);
      for (int x = 0; x < field.mask.cols; ++x) {
        if (!m[x] || !std::isfinite(k_hat[x])) continue;
        for (int k = lo[x]; k <= hi[x]; ++k) {
          cost.volume.at(k, y, x) += weight * std::min(std::abs(k - k_hat[x]), tau);
        }
      }
    }
  }

  // MRF or winner-take-all, inside the band.
  MrfTerms terms;
  terms.valid_mask = cost.valid;
  terms.weights = OrientationEdgeWeights(field.re, field.im, options_.edge_sigma_w);
  terms.band = predicted.band;
  if (summary.propagated && propagation.warm_start && options_.optimizer == Optimizer::kMrf) {
    // Warm start: round(k̂) where predicted, winner-take-all in the band elsewhere.
    terms.initial_labels = WinnerTakeAll(cost.volume, cost.valid, terms.band);
    for (int y = 0; y < terms.initial_labels.rows; ++y) {
      const float* k_hat = predicted.label.ptr<float>(y);
      int* init = terms.initial_labels.ptr<int>(y);
      for (int x = 0; x < terms.initial_labels.cols; ++x) {
        if (std::isfinite(k_hat[x])) init[x] = static_cast<int>(std::lround(k_hat[x]));
      }
    }
  }
  cv::Mat label_map;
  if (options_.optimizer == Optimizer::kMrf) {
    MrfResult mrf = SolveMrf(options_.mrf, cost.volume, terms);
    label_map = mrf.labels;
    summary.mrf = mrf.summary;
  } else {
    label_map = WinnerTakeAll(cost.volume, cost.valid, terms.band);
    summary.mrf.initial_energy = summary.mrf.final_energy =
        MrfEnergy(options_.mrf, cost.volume, terms, label_map);
  }
  clock.Lap("mrf");

  // Refinement and clean-up.
  const RefinedLabels refined =
      options_.refine
          ? RefineLabels(options_.refinement, cost.volume, label_map, cost.valid, terms.weights)
          : IntegerLabels(cost.volume, label_map, cost.valid,
                          options_.cleanup.full_confidence_curvature);
  DepthMap depth = MakeDepthMap(options_.cleanup, refined, labels, camera, &summary.cleanup);
  summary.valid_pixels = summary.cleanup.valid_pixels;
  if (options_.view_support.enabled) {
    summary.view_support = CheckViewSupport(options_.view_support, options_.orientation_cost,
                                            rig_.cameras, pyramids_, reference, &depth);
    summary.valid_pixels -= summary.view_support.dropped_pixels;
  }
  clock.Lap("refinement");
  if (summary.propagated) {
    std::vector<float> errors_mm;
    for (int y = 0; y < depth.depth_m.rows; ++y) {
      const float* z = depth.depth_m.ptr<float>(y);
      const float* z_hat = prediction->depth_m.ptr<float>(y);
      const float* k_hat = predicted.label.ptr<float>(y);
      for (int x = 0; x < depth.depth_m.cols; ++x) {
        if (std::isfinite(z[x]) && std::isfinite(k_hat[x]))
          errors_mm.push_back(1e3f * std::abs(z[x] - z_hat[x]));
      }
    }
    if (!errors_mm.empty()) {
      auto at = [&](double q) { return Quantile(errors_mm, q, QuantileRule::kLower); };
      summary.prediction_error_p50_mm = at(0.5);
      summary.prediction_error_p90_mm = at(0.9);
      summary.prediction_error_p99_mm = at(0.99);
    }
  }
  if (summary.valid_pixels == 0) {
    summary.warning = "no depth survived the clean-up in camera '" + camera.name + "'";
  }
  if (summary_out != nullptr) *summary_out = summary;
  return depth;
}

}  // namespace hair4d
