#include "core/eval/depth_eval.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "core/util/statistics.h"

namespace hair4d {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool ValidDepth(float z) { return std::isfinite(z) && z > 0.0f; }

double ShareBelow(const std::vector<double>& values, double bound) {
  if (values.empty()) return 0.0;
  return static_cast<double>(
             std::count_if(values.begin(), values.end(), [&](double v) { return v <= bound; })) /
         values.size();
}

}  // namespace

std::vector<Eigen::Vector3f> BackProjectDepth(const Camera& camera, const cv::Mat& depth_m,
                                              const cv::Mat& mask) {
  std::vector<Eigen::Vector3f> points;
  for (int y = 0; y < depth_m.rows; ++y) {
    const float* z = depth_m.ptr<float>(y);
    const uchar* m = mask.empty() ? nullptr : mask.ptr<uchar>(y);
    for (int x = 0; x < depth_m.cols; ++x) {
      if (!ValidDepth(z[x]) || (m != nullptr && m[x] == 0)) continue;
      points.push_back(camera.BackProject(Eigen::Vector2d(x, y), z[x]).cast<float>());
    }
  }
  return points;
}

cv::Mat DepthErrorMapMm(const cv::Mat& depth_m, const cv::Mat& true_depth_m,
                        const cv::Mat& true_hair) {
  cv::Mat out(depth_m.size(), CV_32F, cv::Scalar(kNaN));
  for (int y = 0; y < depth_m.rows; ++y) {
    for (int x = 0; x < depth_m.cols; ++x) {
      const float z = depth_m.at<float>(y, x);
      const float t = true_depth_m.at<float>(y, x);
      if (true_hair.at<uchar>(y, x) == 0 || !ValidDepth(z) || !ValidDepth(t)) continue;
      out.at<float>(y, x) = std::abs(z - t) * 1e3f;
    }
  }
  return out;
}

double FScore(double precision, double recall) {
  if (std::isnan(precision) || std::isnan(recall)) return kNaN;
  return precision + recall > 0 ? 2 * precision * recall / (precision + recall) : 0.0;
}

std::vector<double> DirectionErrorsDeg(const std::vector<Eigen::Vector3f>& directions,
                                       const std::vector<StrandHit>& hits) {
  assert(hits.size() == directions.size());
  std::vector<double> out(directions.size(), kNaN);
  for (size_t i = 0; i < directions.size(); ++i) {
    const Eigen::Vector3d d = directions[i].cast<double>();
    const Eigen::Vector3d t = hits[i].tangent.cast<double>();
    const double norms = d.norm() * t.norm();
    if (!std::isfinite(norms) || norms == 0) continue;
    const double cosine = std::min(1.0, std::abs(d.dot(t)) / norms);
    out[i] = std::acos(cosine) * 180.0 / M_PI;
  }
  return out;
}

DirectionScores SummarizeDirectionErrors(const std::vector<double>& errors_deg) {
  std::vector<double> finite;
  for (double e : errors_deg) {
    if (std::isfinite(e)) finite.push_back(e);
  }
  DirectionScores scores;
  scores.points = static_cast<int>(finite.size());
  scores.p90_error_deg = Quantile(finite, 0.9);
  scores.median_error_deg = Quantile(finite, 0.5);
  return scores;
}

cv::Mat DirectionErrorMapDeg(const Camera& camera, const cv::Mat& depth_m, const cv::Mat& direction,
                             const StrandDistance& true_strands) {
  std::vector<Eigen::Vector3f> points, directions;
  std::vector<cv::Point> pixels;
  for (int y = 0; y < depth_m.rows; ++y) {
    for (int x = 0; x < depth_m.cols; ++x) {
      const float z = depth_m.at<float>(y, x);
      const cv::Vec3f d = direction.at<cv::Vec3f>(y, x);
      if (!ValidDepth(z) || !std::isfinite(d[0] + d[1] + d[2])) continue;
      points.push_back(camera.BackProject(Eigen::Vector2d(x, y), z).cast<float>());
      directions.emplace_back(d[0], d[1], d[2]);
      pixels.emplace_back(x, y);
    }
  }
  const std::vector<double> errors = DirectionErrorsDeg(directions, true_strands.Nearest(points));
  cv::Mat out(depth_m.size(), CV_32F, cv::Scalar(kNaN));
  for (size_t i = 0; i < pixels.size(); ++i) out.at<float>(pixels[i]) = errors[i];
  return out;
}

CloudScores ScorePointCloud(const std::vector<Eigen::Vector3f>& points,
                            const std::vector<Eigen::Vector3f>& directions,
                            const std::vector<Eigen::Vector3f>& truth,
                            const StrandDistance& true_strands) {
  assert(directions.empty() || directions.size() == points.size());
  CloudScores scores;
  // Accuracy: reconstructed points to the nearest true strand.
  scores.points = static_cast<int>(points.size());
  const std::vector<StrandHit> hits = true_strands.Nearest(points);
  std::vector<double> accuracy_mm;
  for (const StrandHit& hit : hits) {
    if (std::isfinite(hit.distance_m)) accuracy_mm.push_back(hit.distance_m * 1e3);
  }
  scores.precision_2mm = ShareBelow(accuracy_mm, 2.0);
  scores.accuracy_p90_mm = Quantile(accuracy_mm, 0.9);
  scores.accuracy_median_mm = Quantile(accuracy_mm, 0.5);
  if (!directions.empty()) {
    scores.direction = SummarizeDirectionErrors(DirectionErrorsDeg(directions, hits));
  } else {
    scores.direction.median_error_deg = scores.direction.p90_error_deg = kNaN;
  }

  // Completeness: true points to the nearest reconstructed point.
  scores.truth_points = static_cast<int>(truth.size());
  scores.f_score_2mm = kNaN;
  if (!truth.empty()) {
    std::vector<double> completeness_mm;
    if (points.empty()) {
      completeness_mm.assign(truth.size(), std::numeric_limits<double>::infinity());
    } else {
      const NearestNeighbors3d index(points);
      for (const auto& n : index.Nearest(truth)) completeness_mm.push_back(n.distance_m * 1e3);
    }
    scores.completeness_2mm = ShareBelow(completeness_mm, 2.0);
    scores.completeness_5mm = ShareBelow(completeness_mm, 5.0);
    scores.f_score_2mm = FScore(scores.precision_2mm, scores.completeness_2mm);
  }
  return scores;
}

DepthScores ScoreDepthMap(const Camera& camera, const cv::Mat& depth_m, const cv::Mat& true_depth_m,
                          const cv::Mat& true_hair, const StrandDistance& true_strands) {
  const CloudScores cloud =
      ScorePointCloud(BackProjectDepth(camera, depth_m), {},
                      BackProjectDepth(camera, true_depth_m, true_hair), true_strands);
  DepthScores scores;
  scores.valid_pixels = cloud.points;
  scores.accuracy_median_mm = cloud.accuracy_median_mm;
  scores.accuracy_p90_mm = cloud.accuracy_p90_mm;
  scores.accuracy_within_2mm = scores.precision_2mm = cloud.precision_2mm;
  scores.truth_pixels = cloud.truth_points;
  scores.completeness_2mm = cloud.completeness_2mm;
  scores.completeness_5mm = cloud.completeness_5mm;
  scores.f_score_2mm = cloud.f_score_2mm;

  // Per-pixel depth error on hair pixels, for reference (in double, unlike the map).
  std::vector<double> depth_error_mm;
  for (int y = 0; y < depth_m.rows; ++y) {
    for (int x = 0; x < depth_m.cols; ++x) {
      const float z = depth_m.at<float>(y, x);
      const float t = true_depth_m.at<float>(y, x);
      if (true_hair.at<uchar>(y, x) == 0 || !ValidDepth(z) || !ValidDepth(t)) continue;
      depth_error_mm.push_back(std::abs(z - t) * 1e3);
    }
  }
  scores.depth_error_pixels = static_cast<int>(depth_error_mm.size());
  scores.depth_error_p90_mm = Quantile(depth_error_mm, 0.9);
  scores.depth_error_median_mm = Quantile(depth_error_mm, 0.5);
  return scores;
}

cv::Mat MedianSmoothedTruth(const cv::Mat& true_depth_m, const cv::Mat& true_hair, int window) {
  cv::Mat out(true_depth_m.size(), CV_32F, cv::Scalar(kNaN));
  const int r = window / 2;
  std::vector<double> values;
  for (int y = 0; y < out.rows; ++y) {
    for (int x = 0; x < out.cols; ++x) {
      if (true_hair.at<uchar>(y, x) == 0) continue;
      values.clear();
      for (int v = std::max(0, y - r); v <= std::min(out.rows - 1, y + r); ++v) {
        for (int u = std::max(0, x - r); u <= std::min(out.cols - 1, x + r); ++u) {
          const float t = true_depth_m.at<float>(v, u);
          if (true_hair.at<uchar>(v, u) != 0 && ValidDepth(t)) values.push_back(t);
        }
      }
      if (!values.empty()) out.at<float>(y, x) = static_cast<float>(Quantile(values, 0.5));
    }
  }
  return out;
}

OrientationScores ScoreOrientation(const cv::Mat& re, const cv::Mat& im, const cv::Mat& confidence,
                                   const cv::Mat& true_re, const cv::Mat& true_im,
                                   const cv::Mat& true_hair) {
  std::vector<double> errors_deg, confidences;
  for (int y = 0; y < re.rows; ++y) {
    for (int x = 0; x < re.cols; ++x) {
      if (true_hair.at<uchar>(y, x) == 0) continue;
      const double a = re.at<float>(y, x), b = im.at<float>(y, x);
      if (a == 0.0 && b == 0.0) continue;  // no estimate (outside the mask)
      const double doubled =
          std::atan2(b, a) - std::atan2(true_im.at<float>(y, x), true_re.at<float>(y, x));
      // Doubled-angle difference wrapped to [0, pi], halved: [0, 90] degrees.
      const double wrapped = std::abs(std::remainder(doubled, 2.0 * M_PI));
      errors_deg.push_back(wrapped / 2.0 * 180.0 / M_PI);
      confidences.push_back(confidence.at<float>(y, x));
    }
  }
  OrientationScores scores;
  scores.pixels = static_cast<int>(errors_deg.size());
  if (errors_deg.empty()) {
    scores.median_error_deg = scores.median_error_confident_deg = kNaN;
    return scores;
  }
  std::vector<double> sorted_conf = confidences;
  const double median_conf = Quantile(sorted_conf, 0.5);
  std::vector<double> confident;
  for (size_t i = 0; i < errors_deg.size(); ++i) {
    if (confidences[i] > median_conf) confident.push_back(errors_deg[i]);
  }
  scores.median_error_confident_deg = Quantile(confident, 0.5);
  scores.median_error_deg = Quantile(errors_deg, 0.5);
  return scores;
}

SmoothedOrientation BoxSmoothedTrueOrientation(const cv::Mat& true_re, const cv::Mat& true_im,
                                               const cv::Mat& true_hair, int window) {
  cv::Mat hair, magnitude, sum_re, sum_im, sum_magnitude;
  true_hair.convertTo(hair, CV_32F, 1.0 / 255.0);
  cv::magnitude(true_re, true_im, magnitude);
  const cv::Size box(window, window);
  const cv::Point centre(-1, -1);
  cv::boxFilter(true_re.mul(hair), sum_re, CV_32F, box, centre, false, cv::BORDER_CONSTANT);
  cv::boxFilter(true_im.mul(hair), sum_im, CV_32F, box, centre, false, cv::BORDER_CONSTANT);
  cv::boxFilter(magnitude.mul(hair), sum_magnitude, CV_32F, box, centre, false,
                cv::BORDER_CONSTANT);
  SmoothedOrientation out;
  out.re = cv::Mat::zeros(true_re.size(), CV_32F);
  out.im = cv::Mat::zeros(true_re.size(), CV_32F);
  out.coherence = cv::Mat::zeros(true_re.size(), CV_32F);
  for (int y = 0; y < true_re.rows; ++y) {
    for (int x = 0; x < true_re.cols; ++x) {
      const float total = sum_magnitude.at<float>(y, x);
      if (true_hair.at<uchar>(y, x) == 0 || !(total > 0)) continue;
      const float re = sum_re.at<float>(y, x) / total, im = sum_im.at<float>(y, x) / total;
      out.re.at<float>(y, x) = re;
      out.im.at<float>(y, x) = im;
      out.coherence.at<float>(y, x) = std::hypot(re, im);
    }
  }
  return out;
}

}  // namespace hair4d
