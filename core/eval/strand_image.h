// Pictures of reconstructed strands for `hair4d eval` (docs/FORMATS.md, "Error images"):
// the strands projected into one camera (core/geometry/camera.h, with its distortion) over
// that camera's input image, dimmed, each strand drawn in a colour that a fixed hash of its
// id chooses, so that a strand keeps its colour from frame to frame. Compute only; no I/O.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "core/eval/strand_eval.h"
#include "core/geometry/camera.h"

namespace hair4d {

// Brightness of the input image under the strands, as a share of the original, [0, 1].
constexpr double kStrandImageBackground = 0.35;

// The colour of strand `id` (BGR): a hue from a fixed hash of the id, at full saturation and
// value, so at least one channel is 255.
cv::Vec3b StrandColour(int id);

// `image`: the camera's input image (CV_8UC3, the camera's width × height). Returns it at
// kStrandImageBackground of its brightness with every strand of `strands` drawn as a 1 px
// anti-aliased polyline in its StrandColour; a segment with an end behind the camera is
// not drawn.
cv::Mat RenderStrandImage(const Camera& camera, const cv::Mat& image,
                          const std::vector<ScoredStrand>& strands);

}  // namespace hair4d
