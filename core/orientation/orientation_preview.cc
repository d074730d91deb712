#include "core/orientation/orientation_preview.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace hair4d {

cv::Mat OrientationPreview(const OrientationField& field) {
  cv::Mat hsv(field.height(), field.width(), CV_8UC3);
  for (int y = 0; y < field.height(); ++y) {
    const float* re = field.re.ptr<float>(y);
    const float* im = field.im.ptr<float>(y);
    cv::Vec3b* out = hsv.ptr<cv::Vec3b>(y);
    for (int x = 0; x < field.width(); ++x) {
      // Hue from the doubled angle of O, so it is continuous across θ = 0 ≡ π.
      const double magnitude = std::hypot(re[x], im[x]);
      double angle = std::atan2(im[x], re[x]);  // 2θ in (-π, π]
      if (angle < 0) angle += 2 * M_PI;
      const int hue = static_cast<int>(std::lround(angle / (2 * M_PI) * 180.0)) % 180;
      const int value = static_cast<int>(std::lround(std::clamp(magnitude, 0.0, 1.0) * 255.0));
      out[x] = cv::Vec3b(static_cast<uchar>(hue), 255, static_cast<uchar>(value));
    }
  }
  cv::Mat bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  return bgr;
}

}  // namespace hair4d
