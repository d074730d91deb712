#include "data/synth/renderer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "core/util/error.h"

namespace hair4d::synth {
namespace {

constexpr int kWidth = 160;
constexpr int kHeight = 120;
constexpr int kStrands = 1500;
constexpr double kOcclusionTolerance_m = 0.005;
constexpr double kMinReprojectedShareOnMask = 0.95;
constexpr double kMinVisiblePointShareOnMask = 0.85;    // exact pixel (thin tips miss)
constexpr double kMinVisiblePointShareNearMask = 0.98;  // within one pixel
// The pixel-centre surface lies on its strand: within the drawn half width
// (at most ~0.45 px, measured in the image plane) plus a little depth slack.
constexpr double kMaxCentreToStrand_px = 0.5;
constexpr double kCentreToStrandSlack_m = 5e-4;
constexpr double kMaxOrientationError_rad = 10.0 * M_PI / 180.0;  // joints pick either segment
constexpr double kMinOrientationShare = 0.95;
constexpr double kHeadDepthTolerance_m = 1e-4;

struct Scene {
  HairModel model;
  Rig rig;
  PreparedFrame frame;
};

Scene MakeScene(RigPreset rig_preset, uint32_t seed, int frame = 3) {
  HairOptions o;
  o.strand_count = kStrands;
  o.seed = seed;
  Scene s{GenerateHair(o), MakeRig(rig_preset, kWidth, kHeight), {}};
  StrandSimulator sim(s.model, HeadMotionOptions(), DynamicsOptions(), s.rig.frame_rate_hz);
  s.frame = PrepareFrame(s.model, sim.Frame(frame), RenderOptions());
  return s;
}

std::vector<RenderedView> Render(const Scene& s, const RenderOptions& options = RenderOptions(),
                                 uint32_t seed = 1) {
  return RenderHairViews(s.rig, s.model, {&s.frame}, options, seed, 0);
}

bool SameBytes(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  const size_t bytes = a.total() * a.elemSize();
  return std::memcmp(a.data, b.data, bytes) == 0;
}

class BackScene : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene_ = new Scene(MakeScene(RigPreset::kBack, 5));
    views_ = new std::vector<RenderedView>(Render(*scene_));
  }
  static void TearDownTestSuite() {
    delete views_;
    delete scene_;
  }
  static Scene* scene_;
  static std::vector<RenderedView>* views_;
};
Scene* BackScene::scene_ = nullptr;
std::vector<RenderedView>* BackScene::views_ = nullptr;

TEST_F(BackScene, ViewsHaveExpectedFormats) {
  ASSERT_EQ(views_->size(), 4u);
  for (const RenderedView& v : *views_) {
    EXPECT_EQ(v.color.type(), CV_8UC3);
    EXPECT_EQ(v.color.cols, kWidth);
    EXPECT_EQ(v.color.rows, kHeight);
    EXPECT_EQ(v.mask.type(), CV_8U);
    EXPECT_EQ(v.depth_m.type(), CV_32F);
    EXPECT_EQ(v.strand_id.type(), CV_32S);
    // Hair covers a good part of a back view.
    EXPECT_GT(cv::countNonZero(v.mask), kWidth * kHeight / 10);
  }
}

TEST_F(BackScene, GroundTruthChannelsAgree) {
  for (const RenderedView& v : *views_) {
    for (int y = 0; y < kHeight; ++y) {
      for (int x = 0; x < kWidth; ++x) {
        const bool hair = v.hair.at<float>(y, x) == 1.0f;
        ASSERT_EQ(hair, v.strand_id.at<int>(y, x) > 0);
        ASSERT_EQ(hair, v.confidence.at<float>(y, x) == 1.0f);
        if (hair) {
          ASSERT_EQ(v.mask.at<uchar>(y, x), 255) << "hair pixel centre outside the mask";
          ASSERT_TRUE(std::isfinite(v.depth_m.at<float>(y, x)));
          const float re = v.orientation_re.at<float>(y, x), im = v.orientation_im.at<float>(y, x);
          ASSERT_NEAR(re * re + im * im, 1.0f, 1e-4f);
        }
      }
    }
  }
}

TEST_F(BackScene, DepthReprojectedIntoAnotherViewLandsOnItsHairMask) {
  const Scene& s = *scene_;
  for (int pair = 0; pair < 3; ++pair) {
    const int a = pair, b = pair + 1;
    const Camera& ca = s.rig.cameras[a];
    const Camera& cb = s.rig.cameras[b];
    const RenderedView& va = (*views_)[a];
    const RenderedView& vb = (*views_)[b];
    int counted = 0, on_mask = 0;
    for (int y = 0; y < kHeight; ++y) {
      for (int x = 0; x < kWidth; ++x) {
        if (va.hair.at<float>(y, x) != 1.0f) continue;
        const Eigen::Vector3d p =
            ca.BackProject({double(x), double(y)}, va.depth_m.at<float>(y, x));
        const Eigen::Vector3d pb = cb.CamFromWorld(p);
        const Eigen::Vector2d q = cb.ProjectCam(pb);
        if (!cb.InImage(q)) continue;
        const int u = static_cast<int>(std::lround(q.x())),
                  v = static_cast<int>(std::lround(q.y()));
        const float zb = vb.depth_m.at<float>(v, u);
        // Hidden behind the head in view b: not expected on b's hair mask.
        if (std::isfinite(zb) && zb < pb.z() - kOcclusionTolerance_m &&
            vb.strand_id.at<int>(v, u) == 0)
          continue;
        ++counted;
        if (vb.mask.at<uchar>(v, u) == 255) ++on_mask;
      }
    }
    ASSERT_GT(counted, 500);
    EXPECT_GE(static_cast<double>(on_mask) / counted, kMinReprojectedShareOnMask)
        << "cameras " << a << " -> " << b << ": " << on_mask << " of " << counted;
  }
}

TEST_F(BackScene, VisibleStrandPointsLandOnTheMask) {
  const Scene& s = *scene_;
  for (int c = 0; c < 4; ++c) {
    const Camera& cam = s.rig.cameras[c];
    const RenderedView& v = (*views_)[c];
    int visible = 0, on_mask = 0, near_mask = 0;
    for (const Eigen::Vector3d& p : s.frame.frame.points) {
      const Eigen::Vector3d pc = cam.CamFromWorld(p);
      const Eigen::Vector2d q = cam.ProjectCam(pc);
      if (!cam.InImage(q, 1.0)) continue;
      const int u = static_cast<int>(std::lround(q.x())), w = static_cast<int>(std::lround(q.y()));
      const float z = v.depth_m.at<float>(w, u);
      if (std::isfinite(z) && z < pc.z() - kOcclusionTolerance_m) continue;  // occluded
      ++visible;
      if (v.mask.at<uchar>(w, u) == 255) ++on_mask;
      bool near = false;
      for (int dy = -1; dy <= 1 && !near; ++dy)
        for (int dx = -1; dx <= 1 && !near; ++dx) near = v.mask.at<uchar>(w + dy, u + dx) == 255;
      if (near) ++near_mask;
    }
    ASSERT_GT(visible, 1000);
    EXPECT_GE(static_cast<double>(on_mask) / visible, kMinVisiblePointShareOnMask)
        << "camera " << c;
    EXPECT_GE(static_cast<double>(near_mask) / visible, kMinVisiblePointShareNearMask)
        << "camera " << c;
  }
}

// The pixel-centre depth lies on the strand named by strand_id, and the
// orientation is that strand's projected tangent there.
TEST_F(BackScene, DepthIdAndOrientationDescribeTheSameStrandPoint) {
  const Scene& s = *scene_;
  const HairModel& m = s.model;
  const std::vector<Eigen::Vector3d>& pts = s.frame.frame.points;
  for (int c = 0; c < 4; c += 3) {
    const Camera& cam = s.rig.cameras[c];
    const RenderedView& v = (*views_)[c];
    int hair = 0, close = 0, oriented = 0;
    for (int y = 0; y < kHeight; ++y) {
      for (int x = 0; x < kWidth; ++x) {
        const int id = v.strand_id.at<int>(y, x);
        if (id == 0) continue;
        ++hair;
        const Eigen::Vector3d p =
            cam.BackProject({double(x), double(y)}, v.depth_m.at<float>(y, x));
        const int strand = id - 1;
        double best = 1e9;
        int best_k = -1;
        for (int k = m.offsets[strand]; k + 1 < m.offsets[strand + 1]; ++k) {
          const Eigen::Vector3d d = pts[k + 1] - pts[k];
          const double t = std::clamp((p - pts[k]).dot(d) / d.squaredNorm(), 0.0, 1.0);
          const double dist = (pts[k] + t * d - p).norm();
          if (dist < best) {
            best = dist;
            best_k = k;
          }
        }
        const double footprint_m = v.depth_m.at<float>(y, x) / cam.fx;  // one pixel at this depth
        if (best < kMaxCentreToStrand_px * footprint_m + kCentreToStrandSlack_m) ++close;
        const Eigen::Vector2d a = *cam.Project(pts[best_k]);
        const Eigen::Vector2d b = *cam.Project(pts[best_k + 1]);
        const double theta = std::atan2(b.y() - a.y(), b.x() - a.x());
        const double truth =
            0.5 * std::atan2(v.orientation_im.at<float>(y, x), v.orientation_re.at<float>(y, x));
        double diff = std::fabs(std::remainder(theta - truth, M_PI));
        if (diff < kMaxOrientationError_rad) ++oriented;
      }
    }
    ASSERT_GT(hair, 1000);
    EXPECT_EQ(close, hair) << "camera " << c;
    EXPECT_GE(static_cast<double>(oriented) / hair, kMinOrientationShare) << "camera " << c;
  }
}

TEST_F(BackScene, BackgroundIsNotUniform) {
  const RenderedView& v = (*views_)[0];
  cv::Mat background(v.depth_m.size(), CV_8U, cv::Scalar(0));
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x)
      if (std::isnan(v.depth_m.at<float>(y, x))) background.at<uchar>(y, x) = 255;
  ASSERT_GT(cv::countNonZero(background), kWidth * kHeight / 4);
  cv::Scalar mean, stddev;
  cv::meanStdDev(v.color, mean, stddev, background);
  EXPECT_GT(stddev[0] + stddev[1] + stddev[2], 6.0);
}

TEST(Renderer, HeadDepthIsTheAnalyticEllipsoid) {
  const Scene s = MakeScene(RigPreset::kFront, 5, 0);
  const std::vector<RenderedView> views = Render(s);
  const Camera& cam = s.rig.cameras[0];
  const Eigen::Isometry3d head_from_world = s.frame.frame.world_from_head.inverse();
  int checked = 0;
  for (int y = 0; y < kHeight; y += 3) {
    for (int x = 0; x < kWidth; x += 3) {
      if (views[0].strand_id.at<int>(y, x) != 0) continue;
      const float z = views[0].depth_m.at<float>(y, x);
      const Eigen::Vector2d n = cam.Normalize({double(x), double(y)});
      const Eigen::Vector3d dir = cam.R.transpose() * Eigen::Vector3d(n.x(), n.y(), 1.0);
      const auto hit = s.model.head.Intersect(head_from_world * cam.Center(),
                                              head_from_world.linear() * dir, 1e-3);
      ASSERT_EQ(hit.has_value(), std::isfinite(z)) << x << "," << y;
      if (!hit) continue;
      EXPECT_NEAR(z, *hit, kHeadDepthTolerance_m);
      ++checked;
    }
  }
  EXPECT_GT(checked, 50);
}

TEST(Renderer, SameInputsSameBytesAnyThreadCount) {
  const Scene s = MakeScene(RigPreset::kFront, 5);
  RenderOptions one;
  one.threads = 1;
  one.noise_sigma = 2.0;
  RenderOptions two = one;
  two.threads = 2;
  const std::vector<RenderedView> a = Render(s, one);
  const std::vector<RenderedView> b = Render(s, two);
  const Scene s2 = MakeScene(RigPreset::kFront, 5);
  const std::vector<RenderedView> c = Render(s2, one);
  for (int k = 0; k < 4; ++k) {
    EXPECT_TRUE(SameBytes(a[k].color, b[k].color));
    EXPECT_TRUE(SameBytes(a[k].color, c[k].color));
    EXPECT_TRUE(SameBytes(a[k].mask, c[k].mask));
    EXPECT_TRUE(SameBytes(a[k].strand_id, c[k].strand_id));
    cv::Mat da = a[k].depth_m.clone(), dc = c[k].depth_m.clone();
    EXPECT_TRUE(SameBytes(da, dc));
  }
}

TEST(Renderer, DifferentSeedDifferentImages) {
  const Scene a = MakeScene(RigPreset::kFront, 5);
  const Scene b = MakeScene(RigPreset::kFront, 6);
  const std::vector<RenderedView> va = Render(a), vb = Render(b);
  EXPECT_FALSE(SameBytes(va[0].color, vb[0].color));
  EXPECT_FALSE(SameBytes(va[0].mask, vb[0].mask));
}

TEST(Renderer, NoiseHasTheRequestedSigma) {
  const Scene s = MakeScene(RigPreset::kFront, 5);
  RenderOptions noisy;
  noisy.noise_sigma = 4.0;
  const std::vector<RenderedView> clean = Render(s), with_noise = Render(s, noisy);
  cv::Mat diff;
  cv::subtract(with_noise[0].color, clean[0].color, diff, cv::noArray(), CV_32F);
  cv::Scalar mean, stddev;
  cv::meanStdDev(diff.reshape(1), mean, stddev);
  EXPECT_NEAR(mean[0], 0.0, 0.3);
  EXPECT_NEAR(stddev[0], 4.0, 0.5);  // slightly below 4 where 0/255 clip
}

// Correlation of an image with itself shifted by `dx` pixels along x.
double ShiftCorrelation(const cv::Mat& image, int dx) {
  const cv::Mat a = image(cv::Rect(0, 0, image.cols - dx, image.rows));
  const cv::Mat b = image(cv::Rect(dx, 0, image.cols - dx, image.rows));
  cv::Scalar ma, sa, mb, sb;
  cv::meanStdDev(a, ma, sa);
  cv::meanStdDev(b, mb, sb);
  return (a - ma[0]).dot(b - mb[0]) / (a.total() * sa[0] * sb[0]);
}

TEST(Renderer, GrainyNoiseKeepsItsSigmaAndIsCorrelatedOverItsGrain) {
  const Scene s = MakeScene(RigPreset::kFront, 5);
  RenderOptions white, grainy;
  white.noise_sigma = grainy.noise_sigma = 4.0;
  grainy.noise_grain_px = 2.0;
  const std::vector<RenderedView> clean = Render(s);
  auto noise_of = [&](const RenderOptions& o) {
    cv::Mat diff;
    cv::subtract(Render(s, o)[0].color, clean[0].color, diff, cv::noArray(), CV_32F);
    std::vector<cv::Mat> channels;
    cv::split(diff, channels);
    return channels[1];
  };
  const cv::Mat w = noise_of(white), g = noise_of(grainy);
  cv::Scalar mean, stddev;
  cv::meanStdDev(g, mean, stddev);
  EXPECT_NEAR(mean[0], 0.0, 0.5);
  EXPECT_NEAR(stddev[0], 4.0, 0.6);
  // Gaussian-blurred white noise of sigma s correlates as exp(-d^2 / 4 s^2):
  // 0.94 at one pixel, 0.37 at four; white noise not at all.
  EXPECT_NEAR(ShiftCorrelation(g, 1), 0.94, 0.05);
  EXPECT_NEAR(ShiftCorrelation(g, 4), 0.37, 0.1);
  EXPECT_NEAR(ShiftCorrelation(w, 1), 0.0, 0.05);
  RenderOptions bad;
  bad.noise_grain_px = 9;
  try {
    bad.Validate();
    FAIL() << "no error";
  } catch (const OptionsError& e) {
    EXPECT_EQ(std::string(e.what()), "RenderOptions.noise_grain_px: 9 is outside [0, 8] px");
  }
}

TEST(Renderer, MotionBlurChangesColourNotGroundTruth) {
  HairOptions o;
  o.strand_count = kStrands;
  const HairModel model = GenerateHair(o);
  const Rig rig = MakeRig(RigPreset::kBack, kWidth, kHeight);
  StrandSimulator sim(model, HeadMotionOptions(), DynamicsOptions(), 100.0);
  std::vector<PreparedFrame> frames;
  for (int step = 18; step <= 22; ++step)
    frames.push_back(PrepareFrame(model, sim.FrameAtStep(step), RenderOptions()));
  const RenderedView sharp =
      RenderHairView(rig.cameras[0], model, {&frames[2]}, RenderOptions(), 1);
  const RenderedView blurred = RenderHairView(
      rig.cameras[0], model, {&frames[0], &frames[1], &frames[2], &frames[3], &frames[4]},
      RenderOptions(), 1);
  EXPECT_FALSE(SameBytes(sharp.color, blurred.color));
  EXPECT_TRUE(SameBytes(sharp.strand_id, blurred.strand_id));
  EXPECT_TRUE(SameBytes(sharp.mask, blurred.mask));
}

TEST(Renderer, CheckerboardCornersSitBetweenAlternatingSquares) {
  const Checkerboard board;
  const Rig rig = MakeRig(RigPreset::kCheckerboard, 320, 240);
  const Eigen::Isometry3d pose = BoardPoseAt(board, 0.1);
  const cv::Mat image = RenderBoardView(rig.cameras[1], board, {pose}, RenderOptions(), 1);
  cv::Mat grey;
  cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  const std::vector<Eigen::Vector3d> corners = board.CornersInBoard();
  // Sample along the board diagonals at a third of a square from each corner.
  int checked = 0;
  for (int r = 0; r < board.inner_rows; ++r) {
    for (int c = 0; c < board.inner_cols; ++c) {
      const Eigen::Vector3d corner = corners[r * board.inner_cols + c];
      const double d = board.square_m / 3;
      auto sample = [&](double sx, double sy) {
        const Eigen::Vector2d p =
            *rig.cameras[1].Project(pose * (corner + Eigen::Vector3d(sx * d, sy * d, 0)));
        return static_cast<int>(grey.at<uchar>(static_cast<int>(std::lround(p.y())),
                                               static_cast<int>(std::lround(p.x()))));
      };
      // Square (c, r) (lower right of the corner) is black when c + r is even.
      const bool lower_right_black = (c + r) % 2 == 0;
      const int lr = sample(1, 1), ul = sample(-1, -1), ur = sample(1, -1), ll = sample(-1, 1);
      if (lower_right_black) {
        EXPECT_LT(std::max(lr, ul) + 40, std::min(ur, ll)) << c << "," << r;
      } else {
        EXPECT_LT(std::max(ur, ll) + 40, std::min(lr, ul)) << c << "," << r;
      }
      ++checked;
    }
  }
  EXPECT_EQ(checked, 54);
}

// OpenCV's detector finds the rendered corners where the ground truth puts them.
TEST(Renderer, CheckerboardCornersMatchOpenCvDetection) {
  constexpr double kMaxCornerError_px = 0.35;   // worst corner (oblique views)
  constexpr double kMeanCornerError_px = 0.15;  // 3x3 supersampling and 8-bit quantisation
  constexpr double kMaxCornerBias_px = 0.05;    // mean signed offset: no half-pixel shift
  const Checkerboard board;
  const Rig rig = MakeRig(RigPreset::kCheckerboard, 640, 480);
  for (double t : {0.0, 0.13, 0.31}) {
    const Eigen::Isometry3d pose = BoardPoseAt(board, t);
    for (int c = 0; c < 4; c += 3) {
      const Camera& cam = rig.cameras[c];
      const cv::Mat image = RenderBoardView(cam, board, {pose}, RenderOptions(), 1);
      cv::Mat grey;
      cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
      std::vector<cv::Point2f> found;
      ASSERT_TRUE(
          cv::findChessboardCorners(grey, cv::Size(board.inner_cols, board.inner_rows), found))
          << "t " << t << " camera " << c;
      cv::cornerSubPix(grey, found, cv::Size(5, 5), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-3));
      double worst = 0, sum = 0, bias_x = 0, bias_y = 0;
      for (const cv::Point2f& f : found) {
        double best = 1e9, dx = 0, dy = 0;
        for (const Eigen::Vector3d& corner : board.CornersInBoard()) {
          const Eigen::Vector2d p = *cam.Project(pose * corner);
          const double d = std::hypot(p.x() - f.x, p.y() - f.y);
          if (d < best) {
            best = d;
            dx = f.x - p.x();
            dy = f.y - p.y();
          }
        }
        bias_x += dx / found.size();
        bias_y += dy / found.size();
        worst = std::max(worst, best);
        sum += best;
      }
      EXPECT_LT(worst, kMaxCornerError_px) << "t " << t << " camera " << c;
      EXPECT_LT(sum / found.size(), kMeanCornerError_px) << "t " << t << " camera " << c;
      EXPECT_LT(std::hypot(bias_x, bias_y), kMaxCornerBias_px) << "t " << t << " camera " << c;
    }
  }
}

TEST(RenderOptions, ValidateNamesTheField) {
  RenderOptions o;
  o.supersampling = 4;
  try {
    o.Validate();
    FAIL() << "no error";
  } catch (const OptionsError& e) {
    EXPECT_EQ(std::string(e.what()), "RenderOptions.supersampling: 4 is not odd in [1, 7]");
  }
  o = RenderOptions();
  o.noise_sigma = -1;
  EXPECT_THROW(o.Validate(), OptionsError);
  o = RenderOptions();
  o.lights.clear();
  EXPECT_THROW(o.Validate(), OptionsError);
}

}  // namespace
}  // namespace hair4d::synth
