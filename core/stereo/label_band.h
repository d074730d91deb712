// Per-pixel label bands of the per-frame stereo and the temporal label prediction
// that makes them (ALGORITHM.md §5 "restrict labels per pixel to a band", §8.1).
//
// A band is an inclusive label range [lo, hi] per pixel of the reference view.
// The cost volume, the aggregation and the MRF only work inside it: the band is
// what makes a frame with a prediction cheaper, not a mask applied afterwards.
//
// A prediction gives per pixel the depth expected at frame t and the depth
// interval [near, far] it comes from (z along the reference optical axis,
// metres; NaN = no prediction: no previous depth, a hole, a key-frame). Its
// band covers [near − Δz, far + Δz] converted to labels, plus a margin of
// labels, with Δz = max_speed / frame rate, the farthest hair can move between
// two frames. Pixels without a prediction get the full label range.
#pragma once

#include <opencv2/core.hpp>

#include "core/stereo/depth_labels.h"

namespace hair4d {

// Per-pixel inclusive label range [lo, hi] (CV_32S or CV_16S, height × width).
// Empty maps mean the full range.
struct LabelBand {
  cv::Mat lo;
  cv::Mat hi;
  bool empty() const { return lo.empty(); }
};

// Depth expected at frame t (CV_32F, metres, NaN = none) and the interval it
// comes from (near ≤ depth ≤ far, same size and type).
struct DepthPrediction {
  cv::Mat depth_m;
  cv::Mat near_m;
  cv::Mat far_m;
  bool empty() const { return depth_m.empty(); }
};

struct LabelPropagationOptions {
  // Fastest hair motion the band covers, metres per second; > 0 (ALGORITHM.md §8.1: 3);
  // docs/DEFAULTS.md.
  double max_speed_m_per_s = 1.0;
  // Extra labels on each side of the band; [0, 64].
  int margin_labels = 2;
  // λ_t of the temporal data term λ_t·min(|k − k̂|, τ_t), cost units per label; >= 0;
  // docs/DEFAULTS.md.
  double temporal_weight = 0.004;
  // τ_t, truncation of the temporal term, labels; >= 1.
  int temporal_truncation_labels = 4;
  // Start alpha-expansion from round(k̂) where predicted (else winner-take-all).
  bool warm_start = true;

  // Throws OptionsError naming the field, its value and the rule.
  void Validate() const;
};

// Labels predicted for one frame.
struct PredictedLabels {
  LabelBand band;                 // CV_32S; full range where not predicted
  cv::Mat label;                  // CV_32F fractional k̂, NaN where not predicted
  int predicted_pixels = 0;       // mask pixels with a prediction
  double mean_band_labels = 0.0;  // mean hi − lo + 1 over mask pixels
};

// Band and k̂ of the mask pixels (CV_8U, non-zero = in the stereo) of `labels`
// from `prediction`, Δz = options.max_speed_m_per_s / frame_rate_hz. A pixel
// whose predicted interval misses the label range is not predicted.
PredictedLabels PredictLabels(const DepthPrediction& prediction, const DepthLabels& labels,
                              const cv::Mat& mask, double frame_rate_hz,
                              const LabelPropagationOptions& options);

// `band` widened by `labels` on each side, clamped to [0, num_labels − 1] (CV_32S).
LabelBand WidenBand(const LabelBand& band, int labels, int num_labels);

// The band as CV_32S maps, or two empty maps for an empty band (the full range).
// Throws MismatchError unless lo and hi are width × height.
LabelBand IntegerBand(const LabelBand& band, int width, int height);

}  // namespace hair4d
