#include "core/eval/error_image.h"

#include <cassert>
#include <cstdio>
#include <opencv2/imgproc.hpp>

namespace hair4d {
namespace {

const cv::Scalar kBackground(32, 32, 32);
const cv::Scalar kText(230, 230, 230);
constexpr int kMargin_px = 10;
constexpr int kBarWidth_px = 12;
constexpr double kFontScale = 0.35;

// The colour map applied to 8-bit levels (0 = no error, 255 = full scale).
cv::Mat Colour(const cv::Mat& levels) {
  cv::Mat colour;
  cv::applyColorMap(levels, colour, cv::COLORMAP_TURBO);
  return colour;
}

std::string Tick(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%g", value);
  return text;
}

}  // namespace

cv::Mat RenderErrorImage(const cv::Mat& error, double full_scale, const std::string& unit) {
  assert(error.type() == CV_32F && full_scale > 0);
  cv::Mat out(error.rows, error.cols + kErrorLegendWidth_px, CV_8UC3, kBackground);
  if (error.empty()) return out;
  // The map: NaN compares unequal to itself, so `scored` is the pixels with a value.
  cv::Mat scored, values = error.clone(), levels;
  cv::compare(error, error, scored, cv::CMP_EQ);
  cv::patchNaNs(values, 0.0);
  values.convertTo(levels, CV_8U, 255.0 / full_scale);  // saturates above full scale
  Colour(levels).copyTo(out(cv::Rect(0, 0, error.cols, error.rows)), scored);

  // The legend: a bar from full scale (top) to 0 (bottom), three ticks, the unit.
  const int top = kMargin_px + 14, bottom = error.rows - kMargin_px;
  if (bottom - top < 8) return out;
  cv::Mat ramp(bottom - top + 1, 1, CV_8U);
  for (int i = 0; i < ramp.rows; ++i) {
    ramp.at<uchar>(i) = cv::saturate_cast<uchar>(255.0 * (ramp.rows - 1 - i) / (ramp.rows - 1));
  }
  cv::Mat bar;
  cv::resize(Colour(ramp), bar, cv::Size(kBarWidth_px, ramp.rows), 0, 0, cv::INTER_NEAREST);
  const int bar_x = error.cols + 6;
  bar.copyTo(out(cv::Rect(bar_x, top, kBarWidth_px, bar.rows)));
  const int text_x = bar_x + kBarWidth_px + 4;
  auto put = [&](const std::string& text, int y) {
    cv::putText(out, text, cv::Point(text_x, y), cv::FONT_HERSHEY_SIMPLEX, kFontScale, kText, 1,
                cv::LINE_AA);
  };
  put(Tick(full_scale), top + 4);
  put(Tick(full_scale / 2), (top + bottom) / 2 + 4);
  put("0", bottom + 4);
  cv::putText(out, unit, cv::Point(bar_x, top - 10), cv::FONT_HERSHEY_SIMPLEX, kFontScale, kText, 1,
              cv::LINE_AA);
  return out;
}

}  // namespace hair4d
