// Matching-cost volume of one reference view: one float per (label, pixel).
// Layout is label-major and contiguous: cost[(k * height + y) * width + x], so a
// slice C(., k) is a cv::Mat header without copying (aggregation filters slices;
// the MRF reads a pixel's labels with stride width*height).
#pragma once

#include <cassert>
#include <opencv2/core.hpp>
#include <vector>

namespace hair4d {

class CostVolume {
 public:
  CostVolume() = default;
  CostVolume(int width, int height, int num_labels, float fill = 0.0f)
      : width_(width),
        height_(height),
        num_labels_(num_labels),
        cost_(static_cast<size_t>(width) * height * num_labels, fill) {}

  int width() const { return width_; }
  int height() const { return height_; }
  int num_labels() const { return num_labels_; }
  size_t slice_size() const { return static_cast<size_t>(width_) * height_; }

  float& at(int k, int y, int x) {
    assert(k >= 0 && k < num_labels_ && y >= 0 && y < height_ && x >= 0 && x < width_);
    return cost_[k * slice_size() + static_cast<size_t>(y) * width_ + x];
  }
  float at(int k, int y, int x) const {
    assert(k >= 0 && k < num_labels_ && y >= 0 && y < height_ && x >= 0 && x < width_);
    return cost_[k * slice_size() + static_cast<size_t>(y) * width_ + x];
  }

  // Slice k as a CV_32F header sharing this volume's memory.
  cv::Mat Slice(int k) { return cv::Mat(height_, width_, CV_32F, cost_.data() + k * slice_size()); }
  const cv::Mat Slice(int k) const {
    return cv::Mat(height_, width_, CV_32F, const_cast<float*>(cost_.data()) + k * slice_size());
  }

  float* data() { return cost_.data(); }
  const float* data() const { return cost_.data(); }

 private:
  int width_ = 0;
  int height_ = 0;
  int num_labels_ = 0;
  std::vector<float> cost_;
};

}  // namespace hair4d
