#include "core/masks/plate_mask.h"

#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>

#include "core/util/error.h"

namespace hair4d {
namespace {

template <typename T>
std::string Str(const T& v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

cv::Mat Disc(int radius_px) {
  const int d = 2 * radius_px + 1;
  return cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(d, d));
}

// Removes 255-regions (8-connected) of `mask` smaller than `min_px`.
void RemoveSmallRegions(int min_px, cv::Mat* mask) {
  if (min_px <= 0) return;
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(*mask, labels, stats, centroids, 8, CV_32S);
  for (int y = 0; y < mask->rows; ++y) {
    const int* l = labels.ptr<int>(y);
    uchar* m = mask->ptr<uchar>(y);
    for (int x = 0; x < mask->cols; ++x) {
      if (l[x] > 0 && l[x] < n && stats.at<int>(l[x], cv::CC_STAT_AREA) < min_px) m[x] = 0;
    }
  }
}

// Fills 0-regions (4-connected) of `mask` smaller than `max_px` that do not touch the border.
void FillSmallHoles(int max_px, cv::Mat* mask) {
  if (max_px <= 0) return;
  cv::Mat holes = *mask == 0;
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(holes, labels, stats, centroids, 4, CV_32S);
  std::vector<bool> fill(static_cast<size_t>(n), false);
  for (int c = 1; c < n; ++c) {
    const int x = stats.at<int>(c, cv::CC_STAT_LEFT), y = stats.at<int>(c, cv::CC_STAT_TOP);
    const int w = stats.at<int>(c, cv::CC_STAT_WIDTH), h = stats.at<int>(c, cv::CC_STAT_HEIGHT);
    const bool border = x == 0 || y == 0 || x + w == mask->cols || y + h == mask->rows;
    fill[c] = !border && stats.at<int>(c, cv::CC_STAT_AREA) < max_px;
  }
  for (int y = 0; y < mask->rows; ++y) {
    const int* l = labels.ptr<int>(y);
    uchar* m = mask->ptr<uchar>(y);
    for (int x = 0; x < mask->cols; ++x) {
      if (l[x] > 0 && fill[l[x]]) m[x] = 255;
    }
  }
}

}  // namespace

void PlateMaskOptions::Validate() const {
  auto fail = [](const std::string& field, const std::string& value, const std::string& rule) {
    throw OptionsError("PlateMaskOptions." + field, value + " " + rule);
  };
  if (!(blur_sigma_px >= 0 && blur_sigma_px <= 10))
    fail("blur_sigma_px", Str(blur_sigma_px), "is outside [0, 10]");
  if (!(difference_threshold > 0 && difference_threshold < 255))
    fail("difference_threshold", Str(difference_threshold), "is outside (0, 255)");
  if (texture_radius_px < 1 || texture_radius_px > 32)
    fail("texture_radius_px", Str(texture_radius_px), "is outside [1, 32]");
  if (!(skin_max_texture > 0)) fail("skin_max_texture", Str(skin_max_texture), "must be > 0");
  if (!(skin_r > 0 && skin_r < 1)) fail("skin_r", Str(skin_r), "is outside (0, 1)");
  if (!(skin_g > 0 && skin_g < 1)) fail("skin_g", Str(skin_g), "is outside (0, 1)");
  if (!(skin_max_chroma_distance > 0 && skin_max_chroma_distance <= 1))
    fail("skin_max_chroma_distance", Str(skin_max_chroma_distance), "is outside (0, 1]");
  if (!(skin_min_value >= 0 && skin_min_value <= 255))
    fail("skin_min_value", Str(skin_min_value), "is outside [0, 255]");
  if (skin_grow_px < 0 || skin_grow_px > 32)
    fail("skin_grow_px", Str(skin_grow_px), "is outside [0, 32]");
  if (close_radius_px < 0 || close_radius_px > 32)
    fail("close_radius_px", Str(close_radius_px), "is outside [0, 32]");
  if (open_radius_px < 0 || open_radius_px > 32)
    fail("open_radius_px", Str(open_radius_px), "is outside [0, 32]");
  if (min_component_pixels < 0)
    fail("min_component_pixels", Str(min_component_pixels), "must be >= 0");
  if (max_hole_pixels < 0) fail("max_hole_pixels", Str(max_hole_pixels), "must be >= 0");
}

PlateMaskResult EstimateHairMaskFromPlate(const cv::Mat& image, const cv::Mat& plate,
                                          const PlateMaskOptions& options) {
  options.Validate();
  if (image.type() != CV_8UC3 || plate.type() != CV_8UC3)
    throw MismatchError("background plate", "image and plate must both be 8-bit colour (CV_8UC3)");
  if (image.size() != plate.size())
    throw MismatchError("background plate", "plate is " + Str(plate.cols) + "x" + Str(plate.rows) +
                                                ", image is " + Str(image.cols) + "x" +
                                                Str(image.rows));
  cv::Mat img, plt;
  image.convertTo(img, CV_32FC3);
  plate.convertTo(plt, CV_32FC3);
  if (options.blur_sigma_px > 0) {
    cv::GaussianBlur(img, img, cv::Size(0, 0), options.blur_sigma_px);
    cv::GaussianBlur(plt, plt, cv::Size(0, 0), options.blur_sigma_px);
  }
  cv::Mat diff;
  cv::absdiff(img, plt, diff);
  std::vector<cv::Mat> channels;
  cv::split(diff, channels);
  cv::Mat max_diff = cv::max(cv::max(channels[0], channels[1]), channels[2]);

  PlateMaskResult result;
  cv::compare(max_diff, options.difference_threshold, result.foreground, cv::CMP_GE);
  result.skin = cv::Mat(image.size(), CV_8U, cv::Scalar(0));

  if (options.skin_key) {
    // Texture from the unblurred grey image: strands are finer than the pre-blur.
    cv::Mat grey, gx, gy;
    cv::Mat colour_f;
    image.convertTo(colour_f, CV_32FC3);
    cv::cvtColor(colour_f, grey, cv::COLOR_BGR2GRAY);
    cv::Sobel(grey, gx, CV_32F, 1, 0, 3, 0.125);  // grey levels per pixel
    cv::Sobel(grey, gy, CV_32F, 0, 1, 3, 0.125);
    // Gradients only where the Sobel stencil lies inside the foreground, averaged over the
    // foreground interior of the window: the silhouette edge is no texture.
    cv::Mat interior;
    // The blurred difference reaches ~2 sigma beyond the silhouette: erode past it.
    cv::erode(result.foreground, interior,
              Disc(1 + static_cast<int>(std::ceil(2.0 * options.blur_sigma_px))));
    interior.convertTo(interior, CV_32F, 1.0 / 255.0);
    cv::Mat energy = (gx.mul(gx) + gy.mul(gy)).mul(interior);
    const int d = 2 * options.texture_radius_px + 1;
    cv::boxFilter(energy, energy, CV_32F, cv::Size(d, d), cv::Point(-1, -1), false);
    cv::Mat count;
    cv::boxFilter(interior, count, CV_32F, cv::Size(d, d), cv::Point(-1, -1), false);
    for (int y = 0; y < energy.rows; ++y) {
      float* e = energy.ptr<float>(y);
      const float* n = count.ptr<float>(y);
      for (int x = 0; x < energy.cols; ++x)
        e[x] = n[x] > 0.5f ? e[x] / n[x] : std::numeric_limits<float>::max();
    }
    const float max_energy =
        static_cast<float>(options.skin_max_texture * options.skin_max_texture);
    const float max_chroma2 =
        static_cast<float>(options.skin_max_chroma_distance * options.skin_max_chroma_distance);
    for (int y = 0; y < image.rows; ++y) {
      const cv::Vec3f* c = img.ptr<cv::Vec3f>(y);  // blurred colour: the key is on regions
      const float* e = energy.ptr<float>(y);
      const uchar* f = result.foreground.ptr<uchar>(y);
      uchar* s = result.skin.ptr<uchar>(y);
      for (int x = 0; x < image.cols; ++x) {
        if (f[x] == 0 || e[x] >= max_energy) continue;
        const float b = c[x][0], g = c[x][1], r = c[x][2];
        const float sum = b + g + r;
        if (sum <= 0 || std::max(r, std::max(g, b)) < options.skin_min_value) continue;
        const float dr = r / sum - static_cast<float>(options.skin_r);
        const float dg = g / sum - static_cast<float>(options.skin_g);
        if (dr * dr + dg * dg <= max_chroma2) s[x] = 255;
      }
    }
    // Grow the key into smooth foreground next to it (the silhouette's mixed colours).
    if (options.skin_grow_px > 0) {
      cv::Mat grown, smooth;
      cv::dilate(result.skin, grown, Disc(options.skin_grow_px));
      cv::compare(energy, max_energy, smooth, cv::CMP_LT);
      result.skin = grown & smooth & result.foreground;
    }
  }
  cv::Mat mask = result.foreground & ~result.skin;
  if (options.close_radius_px > 0)
    cv::morphologyEx(mask, mask, cv::MORPH_CLOSE, Disc(options.close_radius_px));
  if (options.open_radius_px > 0)
    cv::morphologyEx(mask, mask, cv::MORPH_OPEN, Disc(options.open_radius_px));
  RemoveSmallRegions(options.min_component_pixels, &mask);
  FillSmallHoles(options.max_hole_pixels, &mask);
  result.mask = mask;
  result.hair_pixels = cv::countNonZero(result.mask);
  result.foreground_pixels = cv::countNonZero(result.foreground);
  result.skin_pixels = cv::countNonZero(result.skin);
  return result;
}

}  // namespace hair4d
