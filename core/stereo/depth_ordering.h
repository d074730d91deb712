// Depth-ordering tests between views (ALGORITHM.md §6, "drop pixels ... that fail a
// cross-view check"), run by the pipeline after FrameStereo on the reference view's map
// against the maps of other views (other reference views, or support maps of the other
// cameras, support_maps.h). Depth = z along each camera's optical axis, metres.
//
// CheckFreeSpace: given the depth maps of the other views
// (FrameStereo run with each camera as reference), a reference point that lies well in
// front of the surface another view sees at its projection would hide that surface from
// that view — it contradicts that view's free space and is dropped. One-sided on purpose:
// a point behind another view's surface is merely hidden from it, and a two-sided depth
// comparison drops right pixels wherever the other map is wrong (tried and removed,
// docs/BENCHMARKS.md, issue 3: second and third passes).
//
// CheckOcclusion is the other direction of the same ordering: another view's surface
// point that lies on a reference pixel's ray well in front of the pixel's depth would
// hide that depth from the reference camera, so the depth is dropped. It is what removes
// the patches a reference map places behind the true hair, which CheckFreeSpace cannot
// see. Hair is a sparse volume, and the other maps hold wrong points of their own, so
// one occluding view is not enough by default (docs/BENCHMARKS.md, issue 4, "Points
// behind the hair").
//
// Compute only, no I/O.
#pragma once

#include <vector>

#include "core/geometry/camera.h"
#include "core/stereo/depth_map.h"
#include "core/stereo/label_band.h"

namespace hair4d {

struct FreeSpaceOptions {
  // A point violates view j's free space when it lies more than this in front of j's
  // depth map at its projection (nearest pixel; depth along j's optical axis), metres; > 0;
  // docs/DEFAULTS.md.
  double min_gap_m = 0.06;
  // Other views whose free space a pixel must violate to be dropped; [1, 16].
  int min_violated_views = 1;

  // Throws OptionsError naming the field, its value and the rule.
  void Validate() const;
};

struct FreeSpaceSummary {
  int checked_pixels = 0;  // valid pixels tested
  int dropped_pixels = 0;  // of those, violating min_violated_views other maps
};

// Drops (NaN depth, confidence 0) the pixels of `depth` whose point lies in front of
// at least options.min_violated_views of the `others` by more than min_gap_m. `others`
// must not contain `depth`; their invalid pixels and pixels outside them prove nothing.
FreeSpaceSummary CheckFreeSpace(const FreeSpaceOptions& options,
                                const std::vector<const DepthMap*>& others, DepthMap* depth);

struct OcclusionOptions {
  // Another view's point occludes a pixel when it lies more than this in front of the
  // pixel's depth (depth along the reference optical axis), metres; > 0.
  double min_gap_m = 0.04;
  // Occluding other views a pixel needs to be dropped; [1, 16].
  int min_views = 2;
  // Each point of another map covers the reference pixels within this many pixels
  // (Chebyshev) of its projection's nearest pixel: 1 suits maps at half the
  // reference's resolution (support maps at level 1); [0, 8].
  int splat_radius_px = 1;

  // Throws OptionsError naming the field, its value and the rule.
  void Validate() const;
};

struct OcclusionSummary {
  int checked_pixels = 0;  // valid pixels tested
  int dropped_pixels = 0;  // of those, occluded by min_views other maps
};

// Per pixel of `depth_m` (CV_32F, NaN = none; a depth map of `camera`), how many of
// `others` occlude it: their valid points, projected into `camera` and splatted over
// options.splat_radius_px, come nearer than the pixel's depth − min_gap_m (CV_8U,
// saturating; 0 where depth_m has no depth). `nearest_m`, when given, gets per pixel the
// depth of the nearest such point over the occluding views (CV_32F, NaN where none
// occludes). Throws MismatchError for a depth_m that is not CV_32F of the camera's size.
cv::Mat CountOccludingViews(const OcclusionOptions& options, const Camera& camera,
                            const cv::Mat& depth_m, const std::vector<const DepthMap*>& others,
                            cv::Mat* nearest_m = nullptr);

// Drops (NaN depth, confidence 0) the pixels of `depth` that at least options.min_views
// of the `others` occlude. `others` must not contain `depth`.
OcclusionSummary CheckOcclusion(const OcclusionOptions& options,
                                const std::vector<const DepthMap*>& others, DepthMap* depth);

// Per pixel of `depth_m` (CV_32F, NaN = none), whether it lies more than min_gap_m
// (metres, > 0) behind its own map's near envelope: the 30th percentile of the block
// medians (4×4 pixels) within ±5 blocks (about ±20 pixels). Such a pixel sees a deeper
// layer of hair through a gap in the layer its neighbours see (CV_8U, 255 = behind; 0 where
// depth_m has no depth or too few neighbours). Throws OptionsError for min_gap_m <= 0.
cv::Mat BehindOwnEnvelope(const cv::Mat& depth_m, double min_gap_m);

// Label propagation's use of the same test: the pixels of `prediction` (of `camera`)
// whose predicted depth at least options.min_views of `others` occlude get their interval
// widened to the nearest occluding point (near_m lowered to its depth; depth and far_m
// kept), so their band holds both the predicted depth and the surface the other views
// see, and the stereo's data term chooses. Returns how many.
int WidenOccludedPrediction(const OcclusionOptions& options, const Camera& camera,
                            const std::vector<const DepthMap*>& others,
                            DepthPrediction* prediction);

}  // namespace hair4d
