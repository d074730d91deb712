// Oriented surface samples of a depth map: the target of template tracking.
// Each valid pixel (every `stride_px`-th) is back-projected to a world point;
// its normal comes from the cross product of central differences of the
// neighbouring points, turned to face the camera. Pixels whose neighbours are
// invalid or across a depth jump get no sample. Metres; compute only.
#pragma once

#include "core/stereo/depth_map.h"
#include "temporal/nonrigid_fit.h"

namespace hair4d {

struct DepthSampleOptions {
  int stride_px = 2;                // sample every n-th pixel in x and y; [1, 16]
  double max_relative_jump = 0.01;  // neighbours differing more (|dz|/z) are a jump; > 0
  // Throws OptionsError naming the field, value and rule.
  void Validate() const;
};

SurfaceSamples SampleDepthMap(const DepthMap& depth, const DepthSampleOptions& options);

}  // namespace hair4d
