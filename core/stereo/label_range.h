// Depth range and label count of a reference view (ALGORITHM.md §2).
//
// Conventions: depth is z along the reference camera's optical axis, metres;
// labels are uniform in inverse depth (DepthLabels). The range comes either
// from the caller (head bounds, previous frame) or from the masks' visual hull:
// candidate depths along the reference rays of mask pixels are kept when their
// projections fall inside all (or all but max_missed_views) of the other
// views' masks, and the range spans the kept depths plus a margin. The label
// count makes one step move the projection in the widest-baseline adjacent
// view by about one pixel: N_d = ceil(max_j f_j·b_j·(1/z_min − 1/z_max)) + 1,
// b_j = |C_j − C_r|, capped.
#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "core/geometry/camera.h"
#include "core/stereo/depth_labels.h"

namespace hair4d {

struct DepthRange {
  double depth_min_m = 0.0;  // nearest depth, metres
  double depth_max_m = 0.0;  // farthest depth, metres
};

struct LabelRangeOptions {
  std::vector<int> adjacent_views;  // views used with the reference; empty = all others
  int max_labels = 128;             // cap on the label count N_d; [2, 1024]
  double search_depth_min_m = 0.1;  // nearest depth tried along reference rays, metres; > 0
  double search_depth_max_m = 5.0;  // farthest depth tried, metres; > search_depth_min_m
  int num_depth_samples = 256;      // candidate depths per ray, uniform in 1/z; [8, 65536]
  int max_missed_views = 1;         // a depth may fall outside this many adjacent masks; [0, 16]
  int pixel_stride = 2;    // reference mask pixels sampled every stride px in x, y; [1, 64]
  double margin_m = 0.01;  // widens the hull range at both ends, metres; [0, 1]
  int num_threads = 2;     // worker threads over rows of VisualHullDepthRange; [1, 64]

  // Throws OptionsError naming the field, its value and the rule.
  void Validate() const;
};

// The label count N_d for `range` (see above), in [2, max_labels]. Throws
// MismatchError on a bad reference index or adjacent view index.
int LabelCount(const std::vector<Camera>& cameras, int reference, const DepthRange& range,
               const LabelRangeOptions& options);

// Labels over `range` with LabelCount labels. Throws MismatchError when the
// range is not 0 < depth_min_m < depth_max_m.
DepthLabels LabelsForRange(const std::vector<Camera>& cameras, int reference,
                           const DepthRange& range, const LabelRangeOptions& options);

// Depth range of the visual hull seen from `reference`, or std::nullopt when no
// candidate survives (no hair in the reference mask, or masks that disagree).
// `masks[i]` is CV_8U of camera i's size, non-zero = hair. Throws MismatchError
// on sizes or counts that do not match the cameras.
std::optional<DepthRange> VisualHullDepthRange(const std::vector<Camera>& cameras,
                                               const std::vector<cv::Mat>& masks, int reference,
                                               const LabelRangeOptions& options);

// Adjacent view indices: options' list, or every camera but the reference.
// Throws MismatchError on an index out of range or equal to the reference.
std::vector<int> AdjacentViews(int num_cameras, int reference, const std::vector<int>& requested);

}  // namespace hair4d
