// View-support (visibility) test of the clean-up (ALGORITHM.md §6, "drop pixels ... that
// fail a cross-view check"): a reference pixel's final depth must be confirmed by at
// least one other view, or it is dropped.
//
// Pixel p with depth z is back-projected to X (depth = z along the reference optical
// axis, metres; pixel centres at integers). Adjacent view j supports p when X
//   1. is in front of j and projects inside j's image,
//   2. lands on j's hair mask (level-0 mask, nearest pixel), and
//   3. (max_view_cost set) j's orientation cost c_j(p, X) — the per-view term of the
//      data term, OrientationViewCost in orientation_cost.h — is at most max_view_cost,
//      i.e. view j actually sees a strand of the reference's orientation there.
// p is kept when at least min_views adjacent views support it. The typical failure it
// removes: hair that only the reference view sees (behind the neck, seen below the chin
// in the front rig): every other view sees skin or background at the true depth, every
// label costs about the truncation, and the MRF's depth is arbitrary — and unverifiable.
// The test uses the orientation fields whatever the data term (they are always computed).
//
// Compute only, no I/O.
#pragma once

#include <optional>
#include <vector>

#include "core/geometry/camera.h"
#include "core/orientation/orientation_field.h"
#include "core/stereo/depth_map.h"
#include "core/stereo/label_band.h"
#include "core/stereo/orientation_cost.h"

namespace hair4d {

struct ViewSupportOptions {
  // Whether FrameStereo runs the test (CheckViewSupport itself always tests).
  bool enabled = false;
  // Largest per-view orientation cost c_j that counts as support, cost units (c_j is in
  // [0, T_d], T_d = OrientationCostOptions::truncation); (0, 2]; nullopt = the mask test
  // alone (conditions 1 and 2).
  std::optional<double> max_view_cost = 0.5;
  // Supporting adjacent views a pixel needs to be kept; [1, 16].
  int min_views = 1;

  // Throws OptionsError naming the field, its value and the rule.
  void Validate() const;
};

struct ViewSupportSummary {
  int checked_pixels = 0;       // valid pixels tested
  int dropped_pixels = 0;       // of those, supported by fewer than min_views views
  int outside_mask_pixels = 0;  // dropped pixels that no view's mask holds (conditions 1–2)
};

// Drops (NaN depth, confidence 0) the pixels of `depth` (a depth map of
// cameras[reference]) that fewer than options.min_views adjacent views support.
// Adjacent views and the per-view cost follow `cost_options` (adjacent_views,
// level_weights, truncation, plane_jacobian / roll_compensation). `pyramids[i]` is
// the orientation pyramid of cameras[i] with its mask. Throws OptionsError /
// MismatchError.
ViewSupportSummary CheckViewSupport(const ViewSupportOptions& options,
                                    const OrientationCostOptions& cost_options,
                                    const std::vector<Camera>& cameras,
                                    const std::vector<OrientationPyramid>& pyramids, int reference,
                                    DepthMap* depth);

}  // namespace hair4d
