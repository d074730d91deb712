#include "temporal/head_tracker.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <opencv2/imgproc.hpp>
#include <optional>

#include "core/util/error.h"

namespace hair4d {
namespace {

// A textured ellipsoid filmed by four cameras around it, 0.8 m away: the answer of every
// pose is known.
constexpr int kWidth = 160, kHeight = 120;
const Eigen::Vector3d kSemiAxes(0.08, 0.10, 0.09);

std::vector<Camera> Cameras() {
  std::vector<Camera> cameras;
  for (int i = 0; i < 4; ++i) {
    const double yaw = (-60.0 + 40.0 * i) * M_PI / 180.0;
    const Eigen::Vector3d eye(0.8 * std::sin(yaw), 0.15, 0.8 * std::cos(yaw));
    cameras.push_back(LookAtCamera("cam" + std::to_string(i), kWidth, kHeight, 220.0, eye,
                                   Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitY()));
  }
  return cameras;
}

// Grey level of the ellipsoid's surface at a head-frame point: a few crossed sinusoids
// (wavelengths of 2.5–4 cm, 5–10 pixels here).
double Texture(const Eigen::Vector3d& p) {
  return 128 + 50 * std::sin(210 * p.x() + 1.0) * std::sin(190 * p.y()) +
         40 * std::sin(160 * p.z() + 150 * p.y() + 0.5) + 20 * std::sin(250 * p.x() - 120 * p.z());
}

struct View {
  cv::Mat grey, mask, depth;
};

// The ellipsoid (centre at the origin of its frame) at `pose` seen by `camera`.
View Render(const Camera& camera, const Eigen::Isometry3d& pose) {
  View v;
  v.grey = cv::Mat(kHeight, kWidth, CV_8U, cv::Scalar(20));
  v.mask = cv::Mat::zeros(kHeight, kWidth, CV_8U);
  v.depth = cv::Mat(kHeight, kWidth, CV_32F, cv::Scalar(NAN));
  const Eigen::Isometry3d head_from_world = pose.inverse();
  const Eigen::Vector3d eye = head_from_world * camera.Center();
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      const Eigen::Vector3d far = head_from_world * camera.BackProject({x, y}, 1.0);
      const Eigen::Vector3d d = far - eye;
      // |(eye + s d) / a|² = 1.
      const Eigen::Vector3d e = eye.cwiseQuotient(kSemiAxes), dd = d.cwiseQuotient(kSemiAxes);
      const double a = dd.squaredNorm(), b = 2 * e.dot(dd), c = e.squaredNorm() - 1;
      const double disc = b * b - 4 * a * c;
      if (disc < 0) continue;
      const double s = (-b - std::sqrt(disc)) / (2 * a);
      const Eigen::Vector3d hit = eye + s * d;
      v.grey.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(Texture(hit));
      v.mask.at<uint8_t>(y, x) = 255;
      v.depth.at<float>(y, x) = static_cast<float>(camera.R.row(2).dot(pose * hit) + camera.t.z());
    }
  }
  return v;
}

Eigen::Isometry3d PoseAt(const Eigen::Vector3d& rotation_vector, const Eigen::Vector3d& centre) {
  const double angle = rotation_vector.norm();
  const Eigen::Quaterniond q =
      angle > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(angle, rotation_vector / angle))
                : Eigen::Quaterniond::Identity();
  return HeadPose(q, centre);
}

struct Scene {
  std::vector<Camera> cameras = Cameras();
  // The true pose at frame f.
  std::function<Eigen::Isometry3d(int)> pose;
  int empty_view_frame = -1;  // camera 1 sees nothing at this frame
  int blind_frame = -1;       // no camera sees anything at this frame
};

struct Frames {
  std::vector<cv::Mat> grey, masks;
  std::vector<DepthMap> depths;
};

Frames FrameOf(const Scene& scene, int f) {
  Frames out;
  for (size_t c = 0; c < scene.cameras.size(); ++c) {
    View v = Render(scene.cameras[c], scene.pose(f));
    if (f == scene.blind_frame || (f == scene.empty_view_frame && c == 1)) {
      v.grey.setTo(20);
      v.mask.setTo(0);
      v.depth.setTo(NAN);
    }
    out.grey.push_back(v.grey);
    out.masks.push_back(v.mask);
    if (c == 0 || c == 2) {
      DepthMap depth;
      depth.depth_m = v.depth;
      depth.camera = scene.cameras[c];
      out.depths.push_back(depth);
    }
  }
  return out;
}

HeadTrackerOptions TestOptions() {
  HeadTrackerOptions o;
  o.upper_share = 1.0;  // a rigid ellipsoid: every sample moves with it
  // The centre of the ellipsoid's curvature (the centroid of the seen cap is not).
  o.centre = HeadCentre::kSphere;
  o.layers = 4;
  o.particles = 300;
  o.appearance_points = 600;
  return o;
}

double RotationErrorDeg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear() * b.linear().transpose()).angle() * 180.0 / M_PI;
}

// Runs frames [0, n) and returns the steps; errors are of the motion since frame 0 (the
// tracker's head frame is the world's axes at its proxy centre there). With `points_only`, the
// first frame gives the surface points of its depth maps instead of the maps, and no later
// frame gives either (a take's head pass from a template).
std::vector<HeadStep> RunFrames(const Scene& scene, int n, const HeadTrackerOptions& options,
                                HeadTracker* given = nullptr, int first = 0,
                                bool points_only = false) {
  std::optional<HeadTracker> own;
  if (given == nullptr) own.emplace(options, scene.cameras);
  HeadTracker& tracker = given != nullptr ? *given : *own;
  std::vector<HeadStep> steps;
  for (int f = first; f < n; ++f) {
    const Frames frames = FrameOf(scene, f);
    HeadFrame frame;
    frame.frame = f;
    frame.grey = frames.grey;
    frame.masks = frames.masks;
    frame.depths = &frames.depths;
    std::vector<Eigen::Vector3d> points;
    if (points_only) {
      frame.depths = nullptr;
      for (const DepthMap& depth : frames.depths) {
        for (int y = 0; y < depth.height(); ++y) {
          for (int x = 0; x < depth.width(); ++x) {
            const float d = depth.depth_m.at<float>(y, x);
            if (f == first && !std::isnan(d)) points.push_back(depth.camera.BackProject({x, y}, d));
          }
        }
      }
      if (f == first) frame.points = &points;
    }
    steps.push_back(tracker.Track(frame));
  }
  return steps;
}

// Motion since frame 0 of the estimate and of the truth, at the true centre.
void ExpectNear(const Scene& scene, const HeadStep& first, const HeadStep& step, double max_deg,
                double max_mm) {
  ASSERT_TRUE(first.pose && step.pose);
  const Eigen::Isometry3d est = *step.pose * first.pose->inverse();
  const Eigen::Isometry3d truth = scene.pose(step.frame) * scene.pose(first.frame).inverse();
  EXPECT_LT(RotationErrorDeg(est, truth), max_deg) << "frame " << step.frame;
  const Eigen::Vector3d c0 = scene.pose(first.frame).translation();
  EXPECT_LT(1e3 * (est * c0 - truth * c0).norm(), max_mm) << "frame " << step.frame;
}

TEST(HeadTracker, FollowsARigidMotionAtConstantVelocity) {
  Scene scene;
  // 1.5 degrees per frame of yaw with a little nod, 1 mm per frame sideways.
  scene.pose = [](int f) {
    return PoseAt(Eigen::Vector3d(0.004, 0.026, 0.0) * f, Eigen::Vector3d(0.001 * f, 0, 0));
  };
  const std::vector<HeadStep> steps = RunFrames(scene, 25, TestOptions());
  EXPECT_TRUE(steps.front().anchored);
  for (const HeadStep& s : steps) {
    EXPECT_EQ(s.views_used, 4) << s.frame;
    ExpectNear(scene, steps.front(), s, 5.0, 5.0);
  }
  // The true motion is large: 38 degrees by the last frame.
  EXPECT_GT(RotationErrorDeg(scene.pose(24), scene.pose(0)), 35.0);
}

// A take's head pass before its chunks: surface points at the first frame (a template's
// vertices) and no depth after it, so it never re-anchors; it follows the motion all the same.
TEST(HeadTracker, SurfacePointsInsteadOfDepthStartATrackThatFollows) {
  Scene scene;
  scene.pose = [](int f) {
    return PoseAt(Eigen::Vector3d(0.004, 0.026, 0.0) * f, Eigen::Vector3d(0.001 * f, 0, 0));
  };
  const std::vector<HeadStep> steps = RunFrames(scene, 15, TestOptions(), nullptr, 0, true);
  EXPECT_TRUE(steps.front().anchored);
  for (const HeadStep& s : steps) {
    EXPECT_EQ(s.anchored, s.frame == 0) << "no depth, no re-anchoring: frame " << s.frame;
    // It lags while it learns the velocity (measured: 4.7 deg, 5.4 mm at frame 6; from depth
    // 3.7 deg, 3.6 mm), then holds the motion (1.2 deg, 2.0 mm at frame 14).
    if (s.frame < 11) ExpectNear(scene, steps.front(), s, 6.0, 6.5);
    if (s.frame >= 11) ExpectNear(scene, steps.front(), s, 2.0, 2.5);
  }
  // Neither depth nor points: nothing to start from.
  HeadTracker tracker(TestOptions(), scene.cameras);
  const Frames frames = FrameOf(scene, 0);
  HeadFrame bare;
  bare.grey = frames.grey;
  bare.masks = frames.masks;
  EXPECT_FALSE(tracker.Track(bare).pose);
  EXPECT_FALSE(tracker.started());
}

TEST(HairFillShare, IsNearOneForABlobAndLowForHairAroundAHole) {
  cv::Mat blob(120, 160, CV_8U, cv::Scalar(0));
  cv::ellipse(blob, {80, 60}, {50, 40}, 0, 0, 360, cv::Scalar(255), cv::FILLED);
  EXPECT_GT(HairFillShare(blob), 0.97);
  // Hair framing a face: the ellipse with an inner ellipse, open at the bottom, left out.
  cv::Mat framed = blob.clone();
  cv::ellipse(framed, {80, 70}, {32, 32}, 0, 0, 360, cv::Scalar(0), cv::FILLED);
  framed.rowRange(80, 120).colRange(48, 112).setTo(0);
  EXPECT_LT(HairFillShare(framed), 0.7);
  EXPECT_GT(HairFillShare(framed), 0.3);
  EXPECT_EQ(HairFillShare(cv::Mat(120, 160, CV_8U, cv::Scalar(0))), 0.0);
  EXPECT_EQ(HairFillShare(cv::Mat()), 0.0);
}

// Auto: the ellipsoid fills its outline in every view, so the head frame's origin is the
// sphere's centre; with a face cut out of the masks it is the centroid.
TEST(HeadTracker, AutoCentreTakesTheSphereOnAFilledOutlineAndTheCentroidAroundAHole) {
  Scene scene;
  scene.pose = [](int) { return Eigen::Isometry3d::Identity(); };
  auto first_step = [&](HeadCentre centre, bool face) {
    HeadTrackerOptions options = TestOptions();
    options.centre = centre;
    Frames frames = FrameOf(scene, 0);
    if (face) {
      for (cv::Mat& mask : frames.masks) {
        cv::ellipse(mask, {kWidth / 2, kHeight / 2 + 10}, {18, 22}, 0, 0, 360, cv::Scalar(0),
                    cv::FILLED);
      }
    }
    HeadFrame frame;
    frame.grey = frames.grey;
    frame.masks = frames.masks;
    frame.depths = &frames.depths;
    HeadTracker tracker(options, scene.cameras);
    return tracker.Track(frame);
  };
  const HeadStep filled = first_step(HeadCentre::kAuto, false);
  ASSERT_TRUE(filled.pose);
  EXPECT_GT(filled.fill_share, kSphereFillShare) << filled.fill_share;
  EXPECT_TRUE(filled.sphere_centre);
  const HeadStep sphere = first_step(HeadCentre::kSphere, false);
  EXPECT_LT((filled.pose->translation() - sphere.pose->translation()).norm(), 1e-12);
  // The sphere's centre is the ellipsoid's (within a few mm); the centroid of the seen cap
  // lies toward the cameras.
  EXPECT_LT(filled.pose->translation().norm(), 0.015);
  const HeadStep centroid = first_step(HeadCentre::kCentroid, false);
  EXPECT_FALSE(centroid.sphere_centre);
  EXPECT_GT(centroid.pose->translation().norm(), 0.03);

  const HeadStep around_face = first_step(HeadCentre::kAuto, true);
  ASSERT_TRUE(around_face.pose);
  EXPECT_LT(around_face.fill_share, kSphereFillShare) << around_face.fill_share;
  EXPECT_FALSE(around_face.sphere_centre);

  // Without masks the depth maps' valid pixels give the outline.
  Frames frames = FrameOf(scene, 0);
  HeadFrame no_masks;
  no_masks.grey = frames.grey;
  no_masks.depths = &frames.depths;
  HeadTrackerOptions options = TestOptions();
  options.centre = HeadCentre::kAuto;
  HeadTracker tracker(options, scene.cameras);
  const HeadStep from_depth = tracker.Track(no_masks);
  ASSERT_TRUE(from_depth.pose);
  EXPECT_GT(from_depth.fill_share, kSphereFillShare) << from_depth.fill_share;
  EXPECT_TRUE(from_depth.sphere_centre);
}

TEST(HeadTracker, StaysPutOnAStaticScene) {
  Scene scene;
  scene.pose = [](int) { return PoseAt(Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 0.01)); };
  const std::vector<HeadStep> steps = RunFrames(scene, 20, TestOptions());
  for (const HeadStep& s : steps) {
    ExpectNear(scene, steps.front(), s, 2.0, 2.5);
  }
}

TEST(HeadTracker, AViewThatSeesNothingIsCountedAndTheTrackRecovers) {
  Scene scene;
  scene.pose = [](int f) {
    return PoseAt(Eigen::Vector3d(0, 0.02, 0.0) * f, Eigen::Vector3d(0, 0.0005 * f, 0));
  };
  scene.empty_view_frame = 8;
  const std::vector<HeadStep> steps = RunFrames(scene, 16, TestOptions());
  EXPECT_EQ(steps[8].views_empty, 1);
  EXPECT_EQ(steps[8].views_used, 3);
  EXPECT_EQ(steps[9].views_empty, 0);
  for (const HeadStep& s : steps) ExpectNear(scene, steps.front(), s, 6.0, 6.0);
}

TEST(HeadTracker, AFrameNoViewSeesHasNoPoseAndTheTrackGoesOn) {
  Scene scene;
  scene.pose = [](int f) {
    return PoseAt(Eigen::Vector3d(0, 0.015, 0.0) * f, Eigen::Vector3d::Zero());
  };
  scene.blind_frame = 6;
  const std::vector<HeadStep> steps = RunFrames(scene, 14, TestOptions());
  EXPECT_FALSE(steps[6].pose.has_value());
  EXPECT_EQ(steps[6].views_empty, 4);
  for (const HeadStep& s : steps) {
    if (s.frame != 6) ExpectNear(scene, steps.front(), s, 6.0, 6.0);
  }
}

TEST(HeadTracker, TheSameSeedGivesTheSameTrackAndAnotherSeedAnother) {
  Scene scene;
  scene.pose = [](int f) {
    return PoseAt(Eigen::Vector3d(0.01, 0.02, 0.0) * f, Eigen::Vector3d(0.0005 * f, 0, 0));
  };
  HeadTrackerOptions options = TestOptions();
  const std::vector<HeadStep> a = RunFrames(scene, 8, options);
  options.num_threads = 2;  // the thread count does not change the track either
  const std::vector<HeadStep> b = RunFrames(scene, 8, options);
  options.seed = 7;
  const std::vector<HeadStep> c = RunFrames(scene, 8, options);
  bool differs = false;
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_TRUE(a[i].pose->matrix() == b[i].pose->matrix()) << "frame " << i;
    differs = differs || !(a[i].pose->matrix() == c[i].pose->matrix());
  }
  EXPECT_TRUE(differs);
}

TEST(HeadTracker, AStateLoadedMidwayContinuesBitForBit) {
  Scene scene;
  scene.pose = [](int f) {
    return PoseAt(Eigen::Vector3d(0.0, 0.02, 0.005) * f, Eigen::Vector3d(0, 0, 0.0008 * f));
  };
  const HeadTrackerOptions options = TestOptions();
  HeadTracker whole(options, scene.cameras);
  const std::vector<HeadStep> all = RunFrames(scene, 12, options, &whole);
  HeadTracker first(options, scene.cameras);
  RunFrames(scene, 6, options, &first);
  HeadTracker resumed(options, scene.cameras);
  resumed.LoadState(first.SaveState(), "state");
  const std::vector<HeadStep> rest = RunFrames(scene, 12, options, &resumed, 6);
  for (size_t i = 0; i < rest.size(); ++i) {
    EXPECT_TRUE(rest[i].pose->matrix() == all[6 + i].pose->matrix()) << "frame " << 6 + i;
  }
  EXPECT_EQ(resumed.SaveState(), whole.SaveState());
  EXPECT_THROW(resumed.LoadState("HEAD", "bad.bin"), FormatError);
}

TEST(HeadTracker, ZeroOrNegativeSigmasAreRefusedByName) {
  HeadTrackerOptions o;
  o.position_sigma_m = 0;
  try {
    o.Validate();
    ADD_FAILURE() << "no error";
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find("position_sigma_m"), std::string::npos) << e.what();
  }
  o = HeadTrackerOptions();
  o.rotation_sigma_rad = -0.01;
  try {
    o.Validate();
    ADD_FAILURE() << "no error";
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find("rotation_sigma_rad"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hair4d
