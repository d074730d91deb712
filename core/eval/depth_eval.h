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
//   depth error   per-pixel |z - z_true| on hair pixels, for reference only;
//   precision     the share of reconstructed points within 2 mm of a strand, and
//   F-score       2PR/(P+R) of precision P and completeness R at 2 mm;
//   direction     for oriented points, the unsigned angle between a point's
//                 direction and the tangent of the nearest true strand segment.
// The same figures score a fused point cloud (ScorePointCloud) against the true
// hair points of several views. Distances are returned in millimetres, angles in
// degrees. Compute only; no file I/O.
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
  double precision_2mm = 0;        // the same share, under its name beside the F-score
  int truth_pixels = 0;            // ground-truth hair pixels of the view
  double completeness_2mm = 0;     // share of truth points within 2 mm
  double completeness_5mm = 0;
  double f_score_2mm = 0;  // FScore(precision_2mm, completeness_2mm); NaN when truth_pixels == 0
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

// Per-pixel |z - z_true| (mm, CV_32F) at hair pixels valid in both maps; NaN elsewhere.
cv::Mat DepthErrorMapMm(const cv::Mat& depth_m, const cv::Mat& true_depth_m,
                        const cv::Mat& true_hair);

// The F-score of a precision and a recall (shares in [0, 1]): 2PR / (P + R), 0 when both
// are 0, NaN when either is NaN.
double FScore(double precision, double recall);

struct DirectionScores {
  int points = 0;               // oriented points scored
  double median_error_deg = 0;  // NaN when points == 0
  double p90_error_deg = 0;
};

// Unsigned angle in degrees, [0, 90], between each direction (any length, sign
// arbitrary) and the tangent of its hit (StrandDistance::Nearest of its point); NaN where
// the direction is zero or not finite, or the hit has no tangent.
std::vector<double> DirectionErrorsDeg(const std::vector<Eigen::Vector3f>& directions,
                                       const std::vector<StrandHit>& hits);

// Count, median and p90 of the finite values of `errors_deg`.
DirectionScores SummarizeDirectionErrors(const std::vector<double>& errors_deg);

// Per pixel of a direction map (CV_32FC3: the world-frame unit tangent at the pixel's
// point, NaN invalid; the size of `depth_m`): the direction error of the pixel's
// back-projected point (degrees, CV_32F); NaN where the depth or the direction is invalid.
cv::Mat DirectionErrorMapDeg(const Camera& camera, const cv::Mat& depth_m, const cv::Mat& direction,
                             const StrandDistance& true_strands);

// A point set against the truth: accuracy and precision of `points`, completeness
// of `truth`, F-score, and the direction error of the points that have a direction.
struct CloudScores {
  int points = 0;
  double accuracy_median_mm = 0;  // NaN when points == 0
  double accuracy_p90_mm = 0;
  double precision_2mm = 0;  // share of points within 2 mm of a true strand
  int truth_points = 0;
  double completeness_2mm = 0;  // share of truth points within 2 mm of a point
  double completeness_5mm = 0;
  double f_score_2mm = 0;     // NaN when truth_points == 0
  DirectionScores direction;  // points == 0 without directions
};

// `directions`: empty, or one per point (zero or NaN = none). `truth`: true hair points
// (BackProjectDepth of the true depth at hair pixels, of one view or several).
CloudScores ScorePointCloud(const std::vector<Eigen::Vector3f>& points,
                            const std::vector<Eigen::Vector3f>& directions,
                            const std::vector<Eigen::Vector3f>& truth,
                            const StrandDistance& true_strands);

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
