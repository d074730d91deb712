// Support maps of the depth-ordering tests with a single reference view (depth_ordering.h,
// CheckFreeSpace): depth maps of the other cameras, made by the same FrameStereo
// pipeline at 1/2^level of the capture's resolution, used only to test the
// reference's depth map (hair4d keeps them in OUT/support/, not as depth outputs).
// At level 1 a support map costs about a quarter of a full-resolution one; the check
// only asks whether a reference point lies tens of millimetres in front of the surface
// another view sees, which the coarse map answers as well.
//
// Level l samples the image at x / 2^l (cv::pyrDown: binomial blur, keep even pixels,
// as the orientation pyramid of orientation_field.h): the camera keeps R, t and the
// distortion, and fx, fy, cx, cy are divided by 2^l. Masks and orientation fields are
// level l and below of the full-resolution orientation pyramid.
// Windows measured in pixels shrink with the image (SupportStereoOptions): the NCC
// window and the aggregation box keep their size in the scene (docs/DEFAULTS.md, "Fixed
// choices").
// Label propagation works as for the reference view: given a prediction per view
// (e.g. the view's previous support map warped by optical flow), a view searches a
// band around it. The caller keeps the maps between frames (hair4d writes them to
// OUT/support/, so a resumed run predicts exactly as the first one did).
//
// Compute only, no I/O.
#pragma once

#include <vector>

#include "core/geometry/rig.h"
#include "core/stereo/depth_map.h"
#include "core/stereo/frame_stereo.h"

namespace hair4d {

struct SupportMapOptions {
  int level = 1;  // support maps at 1/2^level of the capture's resolution; [0, 3]
  // Optimiser of the support maps; docs/DEFAULTS.md.
  Optimizer optimizer = Optimizer::kWinnerTakeAll;
  // With predictions, view v's map is solved on the frames where (frame + v) %
  // solve_interval == 0 and carried forward otherwise (its prediction inside the view's
  // mask becomes the map); frames, [1, 64], 1 = every frame; docs/DEFAULTS.md.
  int solve_interval = 3;

  // Throws OptionsError naming the field, its value and the rule.
  void Validate() const;
};

// `image` through `level` cv::pyrDown steps (level 0: the image itself).
cv::Mat DownsampledImage(const cv::Mat& image, int level);

// `camera` sampled at pixel x / 2^level (see above); size (w + 2^l − 1) / 2^l, as pyrDown.
Camera DownsampledCamera(const Camera& camera, int level);

// `options` for the support maps: NCC window and aggregation radii divided by
// 2^level (rounded, at least 1) and support.optimizer; everything else unchanged.
FrameStereoOptions SupportStereoOptions(const FrameStereoOptions& options,
                                        const SupportMapOptions& support);

class SupportMaps {
 public:
  // `options` are the reference view's; the support maps use them at the lower
  // resolution. Validates both.
  SupportMaps(const Rig& rig, const FrameStereoOptions& options, const SupportMapOptions& support);

  // Depth maps of every camera but `reference` for one frame, in rig order: `images`
  // (CV_8UC3) at the capture's resolution and their orientation `pyramids` as the
  // reference's FrameStereo made them (FrameStereo::pyramids(), masks estimated or
  // given): level l of a support map's pyramid is level `level` + l of these, the
  // coarsest ones computed when missing, and its mask is that level's mask. At
  // level 1 this saves the support maps' own filter bank, about a quarter of the
  // reference's. `predictions` is empty or holds one entry
  // per camera at the support resolution (empty entries: full label range; the
  // reference's entry is ignored). Each map's `camera` is the downsampled camera, so
  // CheckFreeSpace projects into it directly; `summaries`, when given, gets one
  // FrameStereoSummary per map. Throws MismatchError when counts or sizes do not match
  // the rig.
  // `frame` picks the maps solved (SupportMapOptions::solve_interval); a carried
  // map's confidence is 1 where it has a depth, and its summary is empty but for
  // `propagated`, `hair_pixels` and `valid_pixels`.
  std::vector<DepthMap> Reconstruct(const std::vector<cv::Mat>& images,
                                    const std::vector<OrientationPyramid>& pyramids, int reference,
                                    const std::vector<DepthPrediction>& predictions = {},
                                    std::vector<FrameStereoSummary>* summaries = nullptr,
                                    int frame = 0);

  // Whether Reconstruct solves view `view` on `frame` (true without a prediction).
  bool Solves(int frame, int view, bool has_prediction) const {
    return !has_prediction || (frame + view) % solve_interval_ == 0;
  }

  const Rig& rig() const { return rig_; }  // the downsampled rig

 private:
  int level_;
  int solve_interval_;
  std::vector<Camera> full_cameras_;  // the capture's resolution
  Rig rig_;
  OrientationFieldOptions orientation_options_;  // num_levels: the support maps' pyramid
  FrameStereo stereo_;
};

}  // namespace hair4d
