// Colour-coded preview of an orientation field for inspection: hue = θ (θ = 0
// and θ → π are the same red, as the orientations are), value (brightness) =
// confidence F, full saturation; pixels outside the mask are black. Returns a
// CV_8UC3 BGR image; no file I/O, the caller writes it (core/io).
#pragma once

#include <opencv2/core.hpp>

#include "core/orientation/orientation_field.h"

namespace hair4d {

cv::Mat OrientationPreview(const OrientationField& field);

}  // namespace hair4d
