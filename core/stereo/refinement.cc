#include "core/stereo/refinement.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/util/error.h"

namespace hair4d {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

void CheckSize(const cv::Mat& m, const char* name, int type, int width, int height) {
  if (m.empty()) return;
  if (m.cols != width || m.rows != height) {
    throw MismatchError(name, "size " + std::to_string(m.cols) + "x" + std::to_string(m.rows) +
                                  " differs from " + std::to_string(width) + "x" +
                                  std::to_string(height));
  }
  if (m.type() != type) {
    throw MismatchError(
        name, "type " + std::to_string(m.type()) + " is not the expected " + std::to_string(type));
  }
}

}  // namespace

void RefinementOptions::Validate() const {
  if (smoothing_iterations < 0) {
    throw OptionsError("RefinementOptions.smoothing_iterations",
                       std::to_string(smoothing_iterations) + " must be >= 0");
  }
  if (!(smoothing_weight >= 0.0) || !std::isfinite(smoothing_weight)) {
    throw OptionsError("RefinementOptions.smoothing_weight",
                       std::to_string(smoothing_weight) + " must be finite and >= 0");
  }
  if (max_label_jump < 0) {
    throw OptionsError("RefinementOptions.max_label_jump",
                       std::to_string(max_label_jump) + " must be >= 0");
  }
  if (margin_exclusion_labels < 1) {
    throw OptionsError("RefinementOptions.margin_exclusion_labels",
                       std::to_string(margin_exclusion_labels) + " must be >= 1");
  }
}

void CleanupOptions::Validate() const {
  if (max_cost && !(*max_cost > 0.0)) {
    throw OptionsError("CleanupOptions.max_cost", std::to_string(*max_cost) + " must be > 0");
  }
  if (!(min_curvature >= 0.0)) {
    throw OptionsError("CleanupOptions.min_curvature",
                       std::to_string(min_curvature) + " must be >= 0");
  }
  if (min_margin && !std::isfinite(*min_margin)) {
    throw OptionsError("CleanupOptions.min_margin",
                       std::to_string(*min_margin) + " must be finite");
  }
  if (!(full_confidence_curvature > 0.0)) {
    throw OptionsError("CleanupOptions.full_confidence_curvature",
                       std::to_string(full_confidence_curvature) + " must be > 0");
  }
  if (min_component_pixels < 1) {
    throw OptionsError("CleanupOptions.min_component_pixels",
                       std::to_string(min_component_pixels) + " must be >= 1");
  }
  if (!(component_max_label_jump > 0.0)) {
    throw OptionsError("CleanupOptions.component_max_label_jump",
                       std::to_string(component_max_label_jump) + " must be > 0");
  }
}

RefinedLabels RefineLabels(const RefinementOptions& options, const CostVolume& cost,
                           const cv::Mat& labels, const cv::Mat& valid_mask,
                           const EdgeWeights& weights) {
  options.Validate();
  const int width = cost.width();
  const int height = cost.height();
  const int num_labels = cost.num_labels();
  if (labels.empty()) throw MismatchError("labels", "empty label map");
  CheckSize(labels, "labels", CV_32S, width, height);
  CheckSize(valid_mask, "valid_mask", CV_8U, width, height);
  CheckSize(weights.right, "weights.right", CV_32F, width, height);
  CheckSize(weights.down, "weights.down", CV_32F, width, height);

  RefinedLabels out;
  cv::Mat data(height, width, CV_32F, cv::Scalar(kNaN));  // k + δ
  out.curvature = cv::Mat::zeros(height, width, CV_32F);
  out.cost = cv::Mat(height, width, CV_32F, cv::Scalar(kNaN));
  out.margin = cv::Mat(height, width, CV_32F, cv::Scalar(kNaN));
  const int exclusion = options.margin_exclusion_labels;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      if (!valid_mask.empty() && !valid_mask.at<uint8_t>(y, x)) continue;
      const int k = labels.at<int>(y, x);
      if (k == kInvalidLabel) continue;
      if (k < 0 || k >= num_labels) {
        throw MismatchError("labels", "label " + std::to_string(k) + " at pixel (" +
                                          std::to_string(x) + ", " + std::to_string(y) +
                                          ") is outside [0, " + std::to_string(num_labels) + ")");
      }
      const float c0 = cost.at(k, y, x);
      float delta = 0.0f;
      float curvature = 0.0f;
      if (k > 0 && k + 1 < num_labels) {
        const float cm = cost.at(k - 1, y, x);
        const float cp = cost.at(k + 1, y, x);
        const float a = cm - 2.0f * c0 + cp;
        if (a > 0.0f) {
          curvature = a;
          delta = std::clamp(0.5f * (cm - cp) / a, -0.5f, 0.5f);
        }
      }
      data.at<float>(y, x) = static_cast<float>(k) + delta;
      out.curvature.at<float>(y, x) = curvature;
      out.cost.at<float>(y, x) = c0;
      float runner_up = std::numeric_limits<float>::infinity();
      for (int j = 0; j < num_labels; ++j) {
        if (std::abs(j - k) > exclusion) runner_up = std::min(runner_up, cost.at(j, y, x));
      }
      out.margin.at<float>(y, x) = runner_up - c0;
    }
  }

  // Jacobi blending; a neighbour takes part when valid and within τ labels.
  const float beta = static_cast<float>(options.smoothing_weight);
  auto weight = [&](const cv::Mat& m, int y, int x) {
    return m.empty() ? 1.0f : m.at<float>(y, x);
  };
  cv::Mat current = data.clone();
  cv::Mat next = data.clone();
  for (int it = 0; it < options.smoothing_iterations && beta > 0.0f; ++it) {
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {
        const float d = data.at<float>(y, x);
        if (std::isnan(d)) continue;
        const int k = labels.at<int>(y, x);
        float num = 0.0f;
        float den = 0.0f;
        auto add = [&](int qx, int qy, float w) {
          if (qx < 0 || qy < 0 || qx >= width || qy >= height) return;
          const float f = current.at<float>(qy, qx);
          if (std::isnan(f) || std::abs(labels.at<int>(qy, qx) - k) > options.max_label_jump) {
            return;
          }
          num += w * f;
          den += w;
        };
        if (x + 1 < width) add(x + 1, y, weight(weights.right, y, x));
        if (x > 0) add(x - 1, y, weight(weights.right, y, x - 1));
        if (y + 1 < height) add(x, y + 1, weight(weights.down, y, x));
        if (y > 0) add(x, y - 1, weight(weights.down, y - 1, x));
        const float a = out.curvature.at<float>(y, x);
        const float total = a + beta * den;
        next.at<float>(y, x) = total > 0.0f ? (a * d + beta * num) / total : d;
      }
    }
    std::swap(current, next);
  }
  out.labels = current;
  return out;
}

DepthMap MakeDepthMap(const CleanupOptions& options, const RefinedLabels& refined,
                      const DepthLabels& depth_labels, const Camera& camera,
                      CleanupSummary* summary) {
  options.Validate();
  const int width = refined.labels.cols;
  const int height = refined.labels.rows;
  CheckSize(refined.labels, "refined.labels", CV_32F, width, height);
  CheckSize(refined.curvature, "refined.curvature", CV_32F, width, height);
  CheckSize(refined.cost, "refined.cost", CV_32F, width, height);
  CheckSize(refined.margin, "refined.margin", CV_32F, width, height);
  if (camera.width != width || camera.height != height) {
    throw MismatchError("camera " + camera.name,
                        "size " + std::to_string(camera.width) + "x" +
                            std::to_string(camera.height) + " differs from the label map's " +
                            std::to_string(width) + "x" + std::to_string(height));
  }
  CleanupSummary s;
  cv::Mat f = refined.labels.clone();
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      float& label = f.at<float>(y, x);
      if (std::isnan(label)) continue;
      ++s.input_pixels;
      if (options.max_cost && refined.cost.at<float>(y, x) > *options.max_cost) {
        ++s.dropped_cost;
        label = kNaN;
      } else if (refined.curvature.at<float>(y, x) < options.min_curvature) {
        ++s.dropped_curvature;
        label = kNaN;
      } else if (options.min_margin && !refined.margin.empty() &&
                 !(refined.margin.at<float>(y, x) >= *options.min_margin)) {
        ++s.dropped_margin;
        label = kNaN;
      }
    }
  }

  // Connected components (4-neighbours, label jump bounded) by flood fill.
  if (options.min_component_pixels > 1) {
    const float jump = static_cast<float>(options.component_max_label_jump);
    std::vector<int> component(static_cast<size_t>(width) * height, -1);
    std::vector<int> stack;
    std::vector<int> members;
    int next_id = 0;
    for (int start = 0; start < width * height; ++start) {
      if (component[start] >= 0 || std::isnan(f.at<float>(start / width, start % width))) {
        continue;
      }
      members.clear();
      stack.assign(1, start);
      component[start] = next_id;
      while (!stack.empty()) {
        const int p = stack.back();
        stack.pop_back();
        members.push_back(p);
        const int px = p % width;
        const int py = p / width;
        const float fp = f.at<float>(py, px);
        const int nx[4] = {px + 1, px - 1, px, px};
        const int ny[4] = {py, py, py + 1, py - 1};
        for (int i = 0; i < 4; ++i) {
          if (nx[i] < 0 || ny[i] < 0 || nx[i] >= width || ny[i] >= height) continue;
          const int q = ny[i] * width + nx[i];
          const float fq = f.at<float>(ny[i], nx[i]);
          if (component[q] >= 0 || std::isnan(fq) || std::abs(fq - fp) > jump) continue;
          component[q] = next_id;
          stack.push_back(q);
        }
      }
      ++next_id;
      if (static_cast<int>(members.size()) < options.min_component_pixels) {
        for (int p : members) f.at<float>(p / width, p % width) = kNaN;
        s.dropped_component += static_cast<int>(members.size());
      }
    }
  }

  DepthMap out;
  out.labels = depth_labels;
  out.camera = camera;
  out.depth_m = cv::Mat(height, width, CV_32F, cv::Scalar(kNaN));
  out.confidence = cv::Mat::zeros(height, width, CV_32F);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const float label = f.at<float>(y, x);
      if (std::isnan(label)) continue;
      out.depth_m.at<float>(y, x) = static_cast<float>(depth_labels.Depth(label));
      out.confidence.at<float>(y, x) =
          std::min(1.0f, refined.curvature.at<float>(y, x) /
                             static_cast<float>(options.full_confidence_curvature));
      ++s.valid_pixels;
    }
  }
  if (summary) *summary = s;
  return out;
}

}  // namespace hair4d
