#include "tests/core/calib/synthetic_board.h"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

namespace hair4d::calib::testing {
namespace {

constexpr int kTexturePxPerSquare = 64;
constexpr int kSupersample = 3;
constexpr uint8_t kBlack = 30, kWhite = 220, kBackground = 110;

}  // namespace

std::vector<Camera> MakeTestRig() {
  const Eigen::Vector3d target(0, 0, 0), up(0, 1, 0);
  return {
      LookAtCamera("cam0", kImageWidth, kImageHeight, kFocal_px, {0.28, 0.0, -0.80}, target, up),
      LookAtCamera("cam1", kImageWidth, kImageHeight, kFocal_px, {-0.30, 0.02, -0.82}, target, up),
      LookAtCamera("cam2", kImageWidth, kImageHeight, kFocal_px, {0.02, 0.42, -0.70}, target, up),
      LookAtCamera("cam3", kImageWidth, kImageHeight, kFocal_px, {0.20, -0.25, -0.90}, target, up),
  };
}

std::vector<Eigen::Isometry3d> MakeBoardPoses(const CalibrationBoard& board, int count,
                                              unsigned seed, double max_tilt_deg) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const double tilt = max_tilt_deg * M_PI / 180.0;
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < count; ++i) {
    // Board x = world -x, y = world -y (image right and down for the cameras),
    // z = world +z (away from the cameras), then tilted.
    const Eigen::Matrix3d facing =
        Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Matrix3d tilted = (Eigen::AngleAxisd(tilt * unit(rng), Eigen::Vector3d::UnitX()) *
                                    Eigen::AngleAxisd(tilt * unit(rng), Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(0.3 * unit(rng), Eigen::Vector3d::UnitZ()))
                                       .toRotationMatrix() *
                                   facing;
    const Eigen::Vector3d centre(0.09 * unit(rng), 0.06 * unit(rng), 0.08 * unit(rng));
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = tilted;
    pose.translation() = centre - tilted * board.Centre();
    poses.push_back(pose);
  }
  return poses;
}

cv::Mat RenderBoard(const Camera& camera, const CalibrationBoard& board,
                    const Eigen::Isometry3d& world_from_board, double blur_sigma_px) {
  // Texture: printed area from -2 to (inner + 1) squares (one square of white margin).
  const int tex_w = (board.inner_cols + 3) * kTexturePxPerSquare;
  const int tex_h = (board.inner_rows + 3) * kTexturePxPerSquare;
  cv::Mat texture(tex_h, tex_w, CV_8UC1, cv::Scalar(kWhite));
  for (int j = -1; j < board.inner_rows; ++j) {
    for (int i = -1; i < board.inner_cols; ++i) {
      if (((i + j) % 2 + 2) % 2 != 0) continue;  // square (i, j) black when i + j even
      const int x0 = (i + 2) * kTexturePxPerSquare, y0 = (j + 2) * kTexturePxPerSquare;
      texture(cv::Rect(x0, y0, kTexturePxPerSquare, kTexturePxPerSquare)).setTo(kBlack);
    }
  }
  // Texture pixel centre (u, v) -> board (x, y).
  const double s = board.square_m / kTexturePxPerSquare;
  Eigen::Matrix3d board_from_texture;
  board_from_texture << s, 0, -2 * board.square_m + 0.5 * s, 0, s, -2 * board.square_m + 0.5 * s, 0,
      0, 1;
  // Board plane (x, y, 1) -> image: K [r1 r2 t] of cam_from_board.
  const Eigen::Matrix3d r = camera.R * world_from_board.linear();
  const Eigen::Vector3d t = camera.R * world_from_board.translation() + camera.t;
  Eigen::Matrix3d plane;
  plane.col(0) = r.col(0);
  plane.col(1) = r.col(1);
  plane.col(2) = t;
  // Supersampled image: hi-res pixel X = k x + (k - 1) / 2 for low-res x.
  Eigen::Matrix3d hi_from_low;
  hi_from_low << kSupersample, 0, 0.5 * (kSupersample - 1), 0, kSupersample,
      0.5 * (kSupersample - 1), 0, 0, 1;
  const Eigen::Matrix3d h = hi_from_low * camera.K() * plane * board_from_texture;
  cv::Mat h_cv(3, 3, CV_64F);
  for (int y = 0; y < 3; ++y) {
    for (int x = 0; x < 3; ++x) h_cv.at<double>(y, x) = h(y, x);
  }
  cv::Mat hi;
  cv::warpPerspective(texture, hi, h_cv,
                      cv::Size(camera.width * kSupersample, camera.height * kSupersample),
                      cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(kBackground));
  cv::Mat image;
  cv::resize(hi, image, cv::Size(camera.width, camera.height), 0, 0, cv::INTER_AREA);
  if (blur_sigma_px > 0) cv::GaussianBlur(image, image, cv::Size(0, 0), blur_sigma_px);
  return image;
}

std::vector<Eigen::Vector2d> ProjectCorners(const Camera& camera, const CalibrationBoard& board,
                                            const Eigen::Isometry3d& world_from_board) {
  std::vector<Eigen::Vector2d> pixels;
  for (const Eigen::Vector3d& p : board.CornersInBoard()) {
    pixels.push_back(camera.ProjectCam(camera.CamFromWorld(world_from_board * p)));
  }
  return pixels;
}

}  // namespace hair4d::calib::testing
