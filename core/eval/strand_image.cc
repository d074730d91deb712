#include "core/eval/strand_image.h"

#include <cassert>
#include <cmath>
#include <cstdint>
#include <opencv2/imgproc.hpp>
#include <optional>

namespace hair4d {
namespace {

// A 32-bit integer mix (the finaliser of MurmurHash3): neighbouring ids land far apart.
uint32_t Mix(uint32_t h) {
  h ^= h >> 16;
  h *= 0x85ebca6bu;
  h ^= h >> 13;
  h *= 0xc2b2ae35u;
  h ^= h >> 16;
  return h;
}

// cv::line draws at integer coordinates; 4 fractional bits keep sub-pixel positions.
constexpr int kShift = 4;
constexpr double kFarOutside_px = 1e5;
cv::Point Fixed(const Eigen::Vector2d& pixel) {
  return {static_cast<int>(std::lround(pixel.x() * (1 << kShift))),
          static_cast<int>(std::lround(pixel.y() * (1 << kShift)))};
}

}  // namespace

cv::Vec3b StrandColour(int id) {
  // OpenCV's 8-bit hue runs over [0, 180).
  const uchar hue = static_cast<uchar>(Mix(static_cast<uint32_t>(id)) % 180u);
  cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(hue, 255, 255)), bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  return bgr.at<cv::Vec3b>(0, 0);
}

cv::Mat RenderStrandImage(const Camera& camera, const cv::Mat& image,
                          const std::vector<ScoredStrand>& strands) {
  assert(image.type() == CV_8UC3);
  cv::Mat out;
  image.convertTo(out, CV_8UC3, kStrandImageBackground);
  for (const ScoredStrand& strand : strands) {
    const cv::Vec3b c = StrandColour(strand.id);
    const cv::Scalar colour(c[0], c[1], c[2]);
    std::optional<Eigen::Vector2d> previous;
    for (const Eigen::Vector3f& point : strand.points) {
      std::optional<Eigen::Vector2d> pixel = camera.Project(point.cast<double>());
      // Far outside the image (a point near the camera's plane): not drawn, and no overflow
      // of the fixed-point coordinates.
      if (pixel && !camera.InImage(*pixel, -kFarOutside_px)) pixel.reset();
      if (previous && pixel) {
        cv::line(out, Fixed(*previous), Fixed(*pixel), colour, 1, cv::LINE_AA, kShift);
      }
      previous = pixel;
    }
  }
  return out;
}

}  // namespace hair4d
