// Scores of a reconstructed depth map against synthetic ground truth
// (ALGORITHM.md §9). Hair is a volume a few millimetres thick, so the figures
// that count are in 3D:
//   accuracy      for every valid output pixel, the distance from its
//                 back-projected point to the nearest ground-truth strand
//                 polyline (core/eval/strand_distance.h: exact distance to
//                 the segments, found through samples kStrandSpacing_m apart);
//   completeness  for every ground-truth hair pixel, the 3D point its pixel
//                 centre hits (back-projected true depth), and the distance to
//                 the nearest reconstructed point;
//   depth error   per-pixel |z - z_true| on hair pixels, for reference only.
// Distances are returned in millimetres. Compute only; no file I/O.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "core/eval/strand_distance.h"
#include "core/geometry/camera.h"
#include "core/geometry/nearest_neighbors.h"
#include "core/util/statistics.h"  // Quantile, which used to be declared here

namespace hair4d {

// Spacing of the ground-truth strand samples, metres (≤ 0.5 mm, as asked).
constexpr double kStrandSpacing_m = 0.5e-3;

struct DepthScores {
  int valid_pixels = 0;           // reconstructed pixels scored for accuracy
  double accuracy_median_mm = 0;  // NaN when valid_pixels == 0
  double accuracy_p90_mm = 0;
  double accuracy_within_2mm = 0;  // share in [0,1]
  int truth_pixels = 0;            // ground-truth hair pixels of the view
  double completeness_2mm = 0;     // share of truth points within 2 mm
  double completeness_5mm = 0;
  int depth_error_pixels = 0;  // hair pixels valid in both maps
  double depth_error_median_mm = 0;
  double depth_error_p90_mm = 0;
};

// World points of the valid (finite, > 0) pixels of a depth map, optionally
// only where `mask` (CV_8U) is non-zero.
std::vector<Eigen::Vector3f> BackProjectDepth(const Camera& camera, const cv::Mat& depth_m,
                                              const cv::Mat& mask = cv::Mat());

// Scores `depth_m` (CV_32F, NaN invalid) of `camera` against the true depth
// (CV_32F) and hair mask (CV_8U, non-zero = the pixel centre hits hair).
DepthScores ScoreDepthMap(const Camera& camera, const cv::Mat& depth_m, const cv::Mat& true_depth_m,
                          const cv::Mat& true_hair, const StrandDistance& true_strands);

// The smoothed-truth reference: at each hair pixel, the median of the true
// depth over the hair pixels of a window×window neighbourhood; NaN elsewhere.
cv::Mat MedianSmoothedTruth(const cv::Mat& true_depth_m, const cv::Mat& true_hair, int window);

struct OrientationScores {
  int pixels = 0;                         // hair pixels with an estimate
  double median_error_deg = 0;            // over all of them
  double median_error_confident_deg = 0;  // over those with confidence above the median
};

// Angle between estimated and true orientation (both doubled-angle fields
// re/im, CV_32F), at true hair pixels, in degrees in [0, 90].
OrientationScores ScoreOrientation(const cv::Mat& re, const cv::Mat& im, const cv::Mat& confidence,
                                   const cv::Mat& true_re, const cv::Mat& true_im,
                                   const cv::Mat& true_hair);

// The smoothed-truth reference of the orientation figure: at each hair pixel the true
// doubled-angle field (re, im) averaged over the hair pixels of a window×window box,
// and its coherence |average| / (average of |true field|) in [0, 1], to score as the
// confidence; 0 elsewhere. All CV_32F.
struct SmoothedOrientation {
  cv::Mat re, im, coherence;
};
SmoothedOrientation BoxSmoothedTrueOrientation(const cv::Mat& true_re, const cv::Mat& true_im,
                                               const cv::Mat& true_hair, int window);

}  // namespace hair4d
