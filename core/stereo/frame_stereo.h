// The per-frame core of hair4d (ALGORITHM.md §1–§6, Luo et al., CVPR 2012):
// for one frame of a calibrated rig, orientation pyramids of every view, then
// for a reference view: depth labels → matching cost (orientation, the colour
// NCC baseline, or a blend of the two) → structure-aware aggregation → MRF (alpha-expansion) or
// winner-take-all → sub-pixel refinement and clean-up → DepthMap.
//
// Masks: when a view has none, a hair mask is estimated from its orientation
// confidence (EstimateHairMask; documented in docs/FORMATS.md). A frame whose
// reference mask holds fewer than `min_hair_pixels` gets an empty depth map and
// `no_hair` in its summary: an expected outcome, not an error.
// Label propagation (ALGORITHM.md §8.1): given a depth prediction for the frame
// (e.g. the previous frame's depth map warped by optical flow), each pixel with a
// prediction searches only its band k̂ ± Δ (label_band.h) — the costs, the
// aggregation and the MRF do work in proportion to the band — the data term
// gains λ_t·min(|k − k̂|, τ_t), and alpha-expansion starts from round(k̂). Pixels
// without a prediction keep the full label range.
// Compute only: images in, depth maps out; the caller reads and writes files.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/geometry/rig.h"
#include "core/orientation/filter_bank.h"
#include "core/orientation/orientation_field.h"
#include "core/stereo/aggregation.h"
#include "core/stereo/depth_map.h"
#include "core/stereo/label_range.h"
#include "core/stereo/mrf.h"
#include "core/stereo/ncc_cost.h"
#include "core/stereo/orientation_cost.h"
#include "core/stereo/refinement.h"
#include "core/stereo/view_support.h"

namespace hair4d {

// kBlend: (1 − w)·orientation cost + w·colour NCC cost, w = FrameStereoOptions::ncc_weight.
enum class DataTerm { kOrientation, kColorNcc, kBlend };
enum class Optimizer { kMrf, kWinnerTakeAll };

struct MaskEstimateOptions {
  double min_confidence = 0.2;  // orientation confidence F (normalised) that counts as hair; (0, 1)
  int close_radius_px = 4;      // morphological closing radius, pixels; [0, 32]
  int min_component_pixels = 200;  // drop smaller regions, pixels; >= 0
  void Validate() const;
};

struct FrameStereoOptions {
  // The blend of the orientation cost and a 9×9 colour NCC; kOrientation is the paper's
  // term (docs/DEFAULTS.md).
  DataTerm data_term = DataTerm::kBlend;
  FilterBankOptions filter_bank;
  OrientationFieldOptions orientation;
  LabelRangeOptions label_range;
  // Depth range of the labels; nullopt = from the masks' visual hull.
  std::optional<DepthRange> depth_range;
  OrientationCostOptions orientation_cost;
  NccCostOptions ncc_cost;
  double ncc_weight = 0.8;         // w of DataTerm::kBlend; [0, 1]; docs/DEFAULTS.md
  AggregationOptions aggregation;  // none by default (docs/DEFAULTS.md)
  Optimizer optimizer = Optimizer::kMrf;
  MrfOptions mrf;
  double edge_sigma_w = 0.35;  // σ_w of the orientation-weighted smoothness; > 0
  bool refine = true;          // sub-pixel parabola + Beeler blending; false = integer labels
  RefinementOptions refinement;
  CleanupOptions cleanup;
  // Last step of the clean-up: drop pixels no adjacent view supports (view_support.h;
  // adjacent views and per-view cost as in orientation_cost).
  ViewSupportOptions view_support;
  MaskEstimateOptions mask_estimate;
  LabelPropagationOptions propagation;  // used when Reconstruct gets a prediction
  int min_hair_pixels = 100;            // fewer reference mask pixels = "no hair in view"; >= 1

  // Validates every stage's options; throws OptionsError naming the field.
  void Validate() const;
};

struct FrameStereoSummary {
  bool no_hair = false;
  std::string warning;          // empty, or why the depth map is empty
  bool mask_estimated = false;  // the reference mask came from EstimateHairMask
  int hair_pixels = 0;          // reference mask pixels
  int valid_pixels = 0;         // pixels with a depth
  int labels = 0;
  DepthRange depth_range;
  bool propagated = false;        // a prediction was given
  int predicted_pixels = 0;       // mask pixels searched in a band (the rest: full range)
  double mean_band_labels = 0.0;  // mean labels searched per mask pixel
  double label_work_share = 1.0;  // Σ (band + 2) / (mask pixels · labels): share of the
                                  // full range's (pixel, label) entries computed
  // |depth − predicted depth| over valid output pixels with a prediction, mm: the
  // motion the band had to cover (median, p90, p99; 0 without a prediction).
  double prediction_error_p50_mm = 0.0;
  double prediction_error_p90_mm = 0.0;
  double prediction_error_p99_mm = 0.0;
  MrfSummary mrf;
  CleanupSummary cleanup;
  ViewSupportSummary view_support;        // all 0 when the test is off
  std::map<std::string, double> seconds;  // per stage
};

// orientation ← (1 − w)·orientation + w·ncc, entry by entry (DataTerm::kBlend).
// Throws MismatchError when the volumes differ in size.
void BlendCosts(const CostVolume& ncc, float ncc_weight, CostVolume* orientation);

// Hair mask from orientation confidence: F ≥ min_confidence, closed, small
// regions removed (CV_8U, 255 = hair). `field` computed without a mask.
cv::Mat EstimateHairMask(const OrientationField& field, const MaskEstimateOptions& options);

class FrameStereo {
 public:
  // Validates options and builds the filter bank once.
  FrameStereo(const Rig& rig, const FrameStereoOptions& options);

  // Sets the frame: images (CV_8UC3, rig order) and masks (CV_8U or empty Mats).
  // Computes the orientation pyramid of every view (and estimated masks).
  // Throws MismatchError when counts or sizes do not match the rig.
  void SetFrame(const std::vector<cv::Mat>& images, const std::vector<cv::Mat>& masks);

  // Sets the frame from orientation pyramids made elsewhere (e.g. a finer rig's
  // coarser levels, support_maps.h): images (CV_8UC3, rig order) and per view a
  // pyramid of at least options.orientation.num_levels levels whose level 0 has the
  // image's size; the masks are the pyramids' level-0 masks. Throws MismatchError when
  // counts, sizes or level counts do not match.
  void SetFramePyramids(const std::vector<cv::Mat>& images,
                        const std::vector<OrientationPyramid>& pyramids);

  // Depth map of `reference` for the frame set last. With a non-empty
  // `prediction` (the reference view's size) labels are propagated (see above).
  DepthMap Reconstruct(int reference, FrameStereoSummary* summary,
                       const DepthPrediction* prediction = nullptr) const;

  const std::vector<OrientationPyramid>& pyramids() const { return pyramids_; }
  const std::vector<cv::Mat>& masks() const { return masks_; }
  const FilterBank& bank() const { return bank_; }
  double orientation_seconds() const { return orientation_seconds_; }

 private:
  Rig rig_;
  FrameStereoOptions options_;
  FilterBank bank_;
  std::vector<cv::Mat> images_;
  std::vector<cv::Mat> masks_;
  std::vector<bool> mask_estimated_;
  std::vector<OrientationPyramid> pyramids_;
  double orientation_seconds_ = 0.0;
};

}  // namespace hair4d
