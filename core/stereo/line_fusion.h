// Multi-view consistency check and fusion of the strand-level stereo's per-view results
// (ALGORITHM.md §10, last item) into one oriented point cloud. The check follows the
// geometric-consistency fusion of Gipuma (Galliani et al., ICCV 2015) and COLMAP's
// StereoFusion (Schönberger et al., ECCV 2016), with the strand tangent in place of the
// normal.
//
// Conventions: depth is z along the view's optical axis in metres, pixel (x, y) is the
// centre of column x, row y, and directions are unit tangents in the WORLD frame whose sign
// means nothing (a strand has no preferred way along it). A pixel "has a line" when its
// depth is finite and > 0 and its direction finite and non-zero.
//
// Agreement of pixel p of view i with view j: X = the world point of p at its depth;
// q = π_j(X) rounded to the nearest pixel (as Gipuma and COLMAP; no interpolation across
// depth edges); q must have a line, and
//   1. |p − π_i(X_j)| ≤ max_reprojection_px, X_j the world point of q at j's depth;
//   2. |z_j(X) − d_j(q)| ≤ max_relative_depth · d_j(q), z_j(X) the depth of X in view j;
//   3. the unsigned angle between the tangents of p and q ≤ max_angle_deg.
// p is kept when at least min_agreeing_views other views agree. A view with nothing to
// check against (a single non-empty map) therefore keeps nothing. Maps with an empty
// depth_m are skipped: they neither keep pixels nor vouch for others.
//
// Fusion (one point per group of pixels that see the same piece of strand, not one per
// view): views are visited in order. When view i is visited, each of its kept pixels that
// no point holds yet starts a point (raster order; the point's `view` is i); then every kept
// pixel q of a later view j that no point holds yet joins the point of the pixel p of view
// i it agrees with (the test above from j to i), when p has one. Every kept pixel ends in
// exactly one point. A point's position is the mean of its pixels' world points, its
// direction the principal eigenvector of Σ t·tᵀ over its pixels' tangents (sign-invariant;
// signed to agree with the tangent of the pixel that started it), its confidence the mean
// of its pixels' confidences. The output does not depend on num_threads.
//
// Compute only, no I/O.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "core/geometry/camera.h"

namespace hair4d {

// One reference view's result of the strand-level stereo.
struct LineMap {
  Camera camera;
  cv::Mat depth_m;     // CV_32F, camera.height × camera.width, NaN = invalid; empty = skipped
  cv::Mat direction;   // CV_32FC3, unit tangent (x, y, z) in the world frame, sign arbitrary
  cv::Mat confidence;  // CV_32F in [0, 1]
};

struct LineConsistencyOptions {
  // Largest distance between a pixel and its round trip through the other view, pixels;
  // (0, 10].
  double max_reprojection_px = 4.0;
  // Largest depth difference in the other view, fraction of that view's depth; (0, 0.5].
  double max_relative_depth = 0.03;
  // Largest unsigned angle between the two tangents, degrees; (0, 90].
  double max_angle_deg = 30.0;
  // Other views that must agree for a pixel to be kept; [1, 16].
  int min_agreeing_views = 1;
  // Worker threads over the rows of a view; [1, 64]. The result does not depend on it.
  int num_threads = 2;

  // Throws OptionsError naming the field, its value and the rule.
  void Validate() const;
};

// The fused cloud; element k of each vector describes point k.
struct OrientedPoints {
  std::vector<Eigen::Vector3f> positions;   // world frame, metres
  std::vector<Eigen::Vector3f> directions;  // unit tangents, world frame, sign arbitrary
  std::vector<float> confidence;            // [0, 1]
  std::vector<int> view;                    // index (into the maps) of the starting view

  int size() const { return static_cast<int>(positions.size()); }
};

struct LineViewSummary {
  int line_pixels = 0;      // pixels with a line (depth and direction)
  int kept_pixels = 0;      // of those, agreed with by min_agreeing_views other views
  int rejected_pixels = 0;  // line_pixels − kept_pixels
  int fused_points = 0;     // points that started in this view (FuseLineMaps only)
};

struct LineFusionSummary {
  std::vector<LineViewSummary> views;  // one per map, all zero for skipped (empty) maps
  int points = 0;                      // points of the fused cloud (FuseLineMaps only)
};

// Per map, a CV_8U mask, 255 where the pixel is kept (empty for skipped maps). Fills the
// pixel counts of `summary` when given. Throws OptionsError for bad options and
// MismatchError naming the map and the field for a non-empty map of the wrong size or type.
std::vector<cv::Mat> CheckLineConsistency(const LineConsistencyOptions& options,
                                          const std::vector<LineMap>& maps,
                                          LineFusionSummary* summary = nullptr);

// The check, then the fusion of the kept pixels of all maps into one cloud. Same errors.
OrientedPoints FuseLineMaps(const LineConsistencyOptions& options, const std::vector<LineMap>& maps,
                            LineFusionSummary* summary = nullptr);

}  // namespace hair4d
