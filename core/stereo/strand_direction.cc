#include "core/stereo/strand_direction.h"

#include <Eigen/Eigenvalues>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <string>

#include "core/util/error.h"
#include "core/util/parallel_for.h"

namespace hair4d {
namespace {

void Require(bool ok, const std::string& field, double value, const std::string& rule) {
  if (!ok) {
    throw OptionsError("StrandDirectionOptions." + field,
                       "value " + std::to_string(value) + " is invalid: " + rule);
  }
}

// Bilinear (re, im) of a field at (x, y); false outside the image.
bool SampleField(const OrientationField& field, double x, double y, double* re, double* im) {
  float r = 0, i = 0;
  if (!field.Sample(x, y, &r, &i)) return false;
  *re = r;
  *im = i;
  return true;
}

struct Plane {
  Eigen::Vector3d normal;
  double weight;
};

// Tangent closest to every plane; returns eigenvalues ascending.
// `skip`: bit i set = leave plane i out.
Eigen::Vector3d SolveTangent(const std::array<Plane, 16>& planes, int count, unsigned skip,
                             Eigen::Vector3d* eigenvalues) {
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  for (int i = 0; i < count; ++i) {
    if (skip & (1u << i)) continue;
    m += planes[i].weight * planes[i].normal * planes[i].normal.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(m);
  *eigenvalues = solver.eigenvalues();
  return solver.eigenvectors().col(0);
}

}  // namespace

void StrandDirectionOptions::Validate() const {
  Require(min_confidence >= 0 && min_confidence < 1, "min_confidence", min_confidence,
          "must be in [0, 1)");
  Require(max_residual_deg > 0 && max_residual_deg <= 90, "max_residual_deg", max_residual_deg,
          "must be in (0, 90]");
  Require(min_direction_confidence >= 0 && min_direction_confidence < 1, "min_direction_confidence",
          min_direction_confidence, "must be in [0, 1)");
  Require(num_threads >= 1 && num_threads <= 64, "num_threads", num_threads, "must be in [1, 64]");
}

StrandDirectionMap EstimateStrandDirections(const std::vector<Camera>& cameras,
                                            const std::vector<OrientationField>& fields,
                                            int reference, const cv::Mat& depth_m,
                                            const StrandDirectionOptions& options,
                                            StrandDirectionSummary* summary) {
  options.Validate();
  const int n = static_cast<int>(cameras.size());
  if (static_cast<int>(fields.size()) != n || n > 16) {
    throw MismatchError("strand directions", std::to_string(n) + " cameras but " +
                                                 std::to_string(fields.size()) +
                                                 " orientation fields (at most 16 views)");
  }
  if (reference < 0 || reference >= n) {
    throw MismatchError("strand directions",
                        "reference view " + std::to_string(reference) + " is not a camera");
  }
  for (int v = 0; v < n; ++v) {
    if (fields[v].re.cols != cameras[v].width || fields[v].re.rows != cameras[v].height ||
        fields[v].mask.size() != fields[v].re.size()) {
      throw MismatchError("strand directions", "camera " + cameras[v].name +
                                                   ": the orientation field must have the "
                                                   "camera's size");
    }
  }
  const Camera& ref = cameras[reference];
  if (depth_m.type() != CV_32F || depth_m.cols != ref.width || depth_m.rows != ref.height) {
    throw MismatchError("strand directions",
                        "the depth map must be CV_32F of camera " + ref.name + "'s size");
  }
  const float nan = std::nanf("");
  StrandDirectionMap out;
  out.direction.create(depth_m.size(), CV_32FC3);
  out.direction.setTo(cv::Scalar(nan, nan, nan));
  out.confidence = cv::Mat::zeros(depth_m.size(), CV_32F);
  const double max_residual = std::sin(options.max_residual_deg * M_PI / 180.0);
  std::atomic<int> depth_pixels{0}, directions{0}, too_few{0}, low{0}, dropped{0};

  ParallelForEach(0, depth_m.rows, options.num_threads, Split::kInterleaved, [&](int y) {
    int row_depth = 0, row_dir = 0, row_few = 0, row_low = 0, row_dropped = 0;
    std::array<Plane, 16> planes;
    for (int x = 0; x < depth_m.cols; ++x) {
      const float d = depth_m.at<float>(y, x);
      if (!(d > 0) || !std::isfinite(d)) continue;
      ++row_depth;
      const Eigen::Vector3d point = ref.BackProject(Eigen::Vector2d(x, y), d);
      int count = 0, reference_plane = -1;
      for (int v = 0; v < n; ++v) {
        const Camera& camera = cameras[v];
        const auto q = camera.Project(point);
        if (!q || !camera.InImage(*q)) continue;
        const int qx = static_cast<int>(std::lround(q->x()));
        const int qy = static_cast<int>(std::lround(q->y()));
        if (qx < 0 || qy < 0 || qx >= camera.width || qy >= camera.height ||
            fields[v].mask.at<uchar>(qy, qx) == 0) {
          continue;
        }
        double re = 0, im = 0;
        if (!SampleField(fields[v], q->x(), q->y(), &re, &im)) continue;
        const double confidence = std::hypot(re, im);
        if (confidence < options.min_confidence || confidence <= 0) continue;
        const double theta = 0.5 * std::atan2(im, re);
        const Eigen::Vector2d step(std::cos(theta), std::sin(theta));
        const Eigen::Vector2d n0 = camera.Normalize(*q), n1 = camera.Normalize(*q + step);
        const Eigen::Vector3d r0 = camera.R.transpose() * Eigen::Vector3d(n0.x(), n0.y(), 1.0);
        const Eigen::Vector3d r1 = camera.R.transpose() * Eigen::Vector3d(n1.x(), n1.y(), 1.0);
        const Eigen::Vector3d normal = r0.cross(r1);
        if (normal.squaredNorm() < 1e-20) continue;
        if (v == reference) reference_plane = count;
        planes[count++] = {normal.normalized(), confidence};
      }
      if (count < 2) {
        ++row_few;
        continue;
      }
      Eigen::Vector3d eigenvalues;
      Eigen::Vector3d tangent = SolveTangent(planes, count, 0u, &eigenvalues);
      if (count >= 3 && reference_plane >= 0) {
        // Candidates: the reference's plane met with each other view's; keep the one the
        // remaining views agree with best (truncated), then solve over its inliers.
        double best_score = std::numeric_limits<double>::infinity();
        Eigen::Vector3d best = tangent;
        for (int j = 0; j < count; ++j) {
          if (j == reference_plane) continue;
          const Eigen::Vector3d c = planes[reference_plane].normal.cross(planes[j].normal);
          if (c.squaredNorm() < 1e-12) continue;
          const Eigen::Vector3d t = c.normalized();
          double score = 0;
          for (int k = 0; k < count; ++k) {
            if (k == j || k == reference_plane) continue;
            score += planes[k].weight * std::min(std::abs(planes[k].normal.dot(t)), max_residual);
          }
          if (score < best_score) best_score = score, best = t;
        }
        unsigned outliers = 0;
        for (int k = 0; k < count; ++k) {
          if (k != reference_plane && std::abs(planes[k].normal.dot(best)) > max_residual) {
            outliers |= 1u << k;
          }
        }
        if (outliers != 0) ++row_dropped;
        tangent = SolveTangent(planes, count, outliers, &eigenvalues);
      }
      const double trace = eigenvalues.sum();
      const double confidence =
          trace > 0 ? std::clamp(2.0 * (eigenvalues[1] - eigenvalues[0]) / trace, 0.0, 1.0) : 0.0;
      if (confidence < options.min_direction_confidence || confidence <= 0) {
        ++row_low;
        continue;
      }
      out.direction.at<cv::Vec3f>(y, x) =
          cv::Vec3f(static_cast<float>(tangent.x()), static_cast<float>(tangent.y()),
                    static_cast<float>(tangent.z()));
      out.confidence.at<float>(y, x) = static_cast<float>(confidence);
      ++row_dir;
    }
    depth_pixels += row_depth;
    directions += row_dir;
    too_few += row_few;
    low += row_low;
    dropped += row_dropped;
  });
  if (summary) {
    summary->depth_pixels = depth_pixels;
    summary->direction_pixels = directions;
    summary->too_few_views = too_few;
    summary->low_confidence = low;
    summary->dropped_view_pixels = dropped;
  }
  return out;
}

}  // namespace hair4d
