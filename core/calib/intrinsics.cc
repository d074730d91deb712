#include "core/calib/intrinsics.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "core/calib/calibration_error.h"

namespace hair4d::calib {
namespace {

std::vector<cv::Point3f> ObjectPoints(const CalibrationBoard& board) {
  std::vector<cv::Point3f> points;
  for (const Eigen::Vector3d& p : board.CornersInBoard()) {
    points.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()),
                        static_cast<float>(p.z()));
  }
  return points;
}

std::vector<cv::Point2f> ImagePoints(const std::vector<Eigen::Vector2d>& corners) {
  std::vector<cv::Point2f> points;
  points.reserve(corners.size());
  for (const Eigen::Vector2d& c : corners) {
    points.emplace_back(static_cast<float>(c.x()), static_cast<float>(c.y()));
  }
  return points;
}

cv::Mat CameraMatrix(const Camera& camera) {
  cv::Mat k = (cv::Mat_<double>(3, 3) << camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
  return k;
}

cv::Mat DistortionVector(const Camera& camera) {
  cv::Mat d(1, 5, CV_64F);
  for (int i = 0; i < 5; ++i) d.at<double>(0, i) = camera.distortion[i];
  return d;
}

}  // namespace

std::string DistortionModelName(DistortionModel model) {
  switch (model) {
    case DistortionModel::kNone:
      return "none";
    case DistortionModel::kRadial:
      return "radial";
    case DistortionModel::kFull:
      return "full";
  }
  return "none";
}

std::optional<DistortionModel> ParseDistortionModel(const std::string& name) {
  if (name == "none") return DistortionModel::kNone;
  if (name == "radial") return DistortionModel::kRadial;
  if (name == "full") return DistortionModel::kFull;
  return std::nullopt;
}

IntrinsicsResult CalibrateIntrinsics(const CameraDetections& detections,
                                     const CalibrationBoard& board, DistortionModel model,
                                     int min_views, int max_views) {
  const int views = static_cast<int>(detections.corners_px.size());
  if (views < min_views) {
    throw CalibrationError(
        detections.source,
        "camera " + detections.name + ": the board (" + std::to_string(board.inner_cols) + "x" +
            std::to_string(board.inner_rows) + " inner corners) was found in " +
            std::to_string(views) + " of " + std::to_string(detections.frames_read) +
            " frames; its intrinsics need at least " + std::to_string(min_views));
  }
  const std::vector<cv::Point3f> object = ObjectPoints(board);
  std::vector<std::vector<cv::Point3f>> object_points;
  std::vector<std::vector<cv::Point2f>> image_points;
  const int used = std::min(views, max_views);
  int index = 0, next = 0;
  for (const auto& [frame, corners] : detections.corners_px) {
    // Take view `index` when it is the next of `used` evenly spread picks.
    const int pick = static_cast<int>((static_cast<long long>(next) * views) / used);
    if (next < used && index == pick) {
      object_points.push_back(object);
      image_points.push_back(ImagePoints(corners));
      ++next;
    }
    ++index;
  }

  int flags = 0;
  switch (model) {
    case DistortionModel::kNone:
      flags = cv::CALIB_ZERO_TANGENT_DIST | cv::CALIB_FIX_K1 | cv::CALIB_FIX_K2 | cv::CALIB_FIX_K3;
      break;
    case DistortionModel::kRadial:
      flags = cv::CALIB_ZERO_TANGENT_DIST | cv::CALIB_FIX_K3;
      break;
    case DistortionModel::kFull:
      flags = 0;
      break;
  }
  cv::Mat k = cv::Mat::eye(3, 3, CV_64F);
  cv::Mat dist = cv::Mat::zeros(1, 5, CV_64F);
  std::vector<cv::Mat> rvecs, tvecs;
  const double rms = cv::calibrateCamera(
      object_points, image_points, cv::Size(detections.width, detections.height), k, dist, rvecs,
      tvecs, flags, cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));

  IntrinsicsResult result;
  result.camera.name = detections.name;
  result.camera.width = detections.width;
  result.camera.height = detections.height;
  result.camera.fx = k.at<double>(0, 0);
  result.camera.fy = k.at<double>(1, 1);
  result.camera.cx = k.at<double>(0, 2);
  result.camera.cy = k.at<double>(1, 2);
  for (int i = 0; i < 5; ++i) result.camera.distortion[i] = dist.at<double>(0, i);
  result.rms_px = rms;
  result.views_used = used;
  return result;
}

std::map<int, Eigen::Isometry3d> EstimateBoardPoses(const CameraDetections& detections,
                                                    const CalibrationBoard& board,
                                                    const Camera& camera) {
  const std::vector<cv::Point3f> object = ObjectPoints(board);
  const cv::Mat k = CameraMatrix(camera), dist = DistortionVector(camera);
  std::map<int, Eigen::Isometry3d> poses;
  for (const auto& [frame, corners] : detections.corners_px) {
    const std::vector<cv::Point2f> image = ImagePoints(corners);
    cv::Mat rvec, tvec;
    if (!cv::solvePnP(object, image, k, dist, rvec, tvec, false, cv::SOLVEPNP_IPPE)) continue;
    cv::solvePnPRefineLM(object, image, k, dist, rvec, tvec);
    cv::Mat r;
    cv::Rodrigues(rvec, r);
    Eigen::Matrix3d rotation;
    Eigen::Vector3d translation;
    cv::cv2eigen(r, rotation);
    cv::cv2eigen(tvec, translation);
    Eigen::Isometry3d cam_from_board = Eigen::Isometry3d::Identity();
    cam_from_board.linear() = rotation;
    cam_from_board.translation() = translation;
    poses[frame] = cam_from_board;
  }
  return poses;
}

}  // namespace hair4d::calib
