// The head's rigid pose through a sequence, by a particle filter over several calibrated
// views, in the manner of Kobayashi et al. (IEICE Trans. J90-D(8), 2007; seed 002): a
// state, a constant-velocity motion model with Gaussian noise, weights from an image
// likelihood in each view multiplied over the views, resampling.
//
//   - State: the full rigid pose, a rotation and the head centre's position (seed 002 keeps
//     position and yaw only, for people walking upright; a head nods and tilts too).
//   - Motion: each particle carries its own velocity (angular, about the centre, and of
//     the centre) and moves by it every frame; Gaussian noise changes the velocity:
//     position_sigma_m per frame on each axis of the centre's, rotation_sigma_rad on each
//     axis of the angular one (seed 002 takes the velocity from the last two estimates,
//     which feeds each estimate's noise back into the next prediction: measured, a static
//     scene then drifts by degrees).
//   - Likelihood, per view: the head proxy's appearance samples (hair surface points of an
//     anchor frame, each with its band-passed grey level in every view that saw it there)
//     moved by the particle's pose and projected into the view. Their grey levels now
//     against then, by normalised cross-correlation (so a change of shading as the head
//     turns under world-fixed lights does not count), and the share that lands inside the
//     view's hair mask: log L_v = −β ((1 − NCC_v) + silhouette_weight · (1 − inside_v)).
//     The views multiply: log L = Σ_v log L_v. A view whose mask is empty for the frame,
//     or with too few samples facing it, drops out (counted). β is set per frame so that
//     the effective sample size after weighting is survival_share of the particles (the
//     annealing schedule of Deutscher et al., CVPR 2000): the selection is as sharp as
//     the views can tell the particles apart, whatever the texture and the noise.
//   - Resampling: systematic, when the effective sample size falls below
//     resample_ess_share of the particles. The estimate is the weighted mean (rotations
//     by their normalised weighted quaternion sum) or the heaviest particle.
//   - Proxy: an ellipsoid around the anchor's surface points (their principal axes and
//     extents), for display; the head frame's origin is its centre (HeadCentre) at the
//     first frame, its axes the world's there, so a pose is the head's motion since the
//     first frame. Appearance samples come from the upper upper_share of the hair (along
//     the cameras' mean up direction): hair near the roots moves with the head, hair
//     below lags and sways.
//   - Anchor: the appearance samples come from the first frame's depth maps; when fewer
//     than reanchor_share of them face any camera that saw them, they are taken again
//     from the current frame's depth maps at the current estimate.
//
// Metres, radians, world frame. Compute only; deterministic for a seed and a thread
// count... and for any thread count: each particle's likelihood is computed alone.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <limits>
#include <opencv2/core.hpp>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "core/geometry/camera.h"
#include "core/stereo/depth_map.h"

namespace hair4d {

// Where the head frame's origin, the centre the particles rotate about, is put at the
// first frame: the centroid of the surface points, the centre of the least-squares sphere
// through them (the centre of the hair's curvature), or (auto) the sphere where the views'
// hair fills its outline (HairFillShare ≥ kSphereFillShare: a cap of hair, the back or top of
// a head) and the centroid where it frames a hole (a face). Measured
// (docs/notes/2026-12-25-head-centre.md): on a cap the centroid lies on the visible hair,
// where a rotation and a shift are hardly told apart (back rig: 1.6–4.7° of rotation error);
// the sphere puts the centre behind it (0.6–1.7°). On the front rig's hair, which frames the
// face, the sphere's centre lands 10 cm behind the head (3.2°) and the centroid is inside it
// (0.85°).
enum class HeadCentre { kAuto, kCentroid, kSphere };

// The share of the convex hull of the non-zero pixels of `hair` (CV_8U) that they cover; 0
// for fewer than three pixels. Near 1 for a blob, about 0.6 for hair around a face.
double HairFillShare(const cv::Mat& hair);

// The fill share from which HeadCentre::kAuto takes the sphere (front rig 0.54–0.66 per view,
// back rig 0.83–0.97).
constexpr double kSphereFillShare = 0.75;

struct HeadTrackerOptions {
  int particles = 400;                // number of particles; [16, 20000]
  double position_sigma_m = 0.0005;   // change of the centre's velocity per frame and axis, m; > 0
  double rotation_sigma_rad = 0.002;  // change of the angular velocity per frame and axis, rad; > 0
  double resample_ess_share = 0.5;    // resample below this share of particles as ESS; (0, 1]
  int appearance_points = 1500;       // appearance samples taken at an anchor; [50, 20000]
  int layers = 2;                     // annealed weighting layers per frame; [1, 10]
  double survival_share = 0.3;        // effective sample size the weighting keeps, share; (0, 1)
  double silhouette_weight = 1.0;     // weight of the mask term beside the NCC; [0, 10]
  double upper_share = 0.25;          // samples from this upper share of the hair only; (0, 1]
  double reanchor_share = 0.5;        // re-anchor when fewer samples face a camera; [0, 1]
  HeadCentre centre = HeadCentre::kAuto;  // the head frame's origin (see HeadCentre)
  bool mode_estimate = false;             // the heaviest particle, not the weighted mean
  int seed = 1;                           // random seed of the motion noise and resampling; >= 0
  int num_threads = 1;                    // worker threads; [1, 64]

  // Throws OptionsError naming the field, the value and the rule.
  void Validate() const;
};

// One frame's views: grey images (CV_8U), masks (CV_8U, 255 = hair; empty vector when the
// capture has none), one per camera of `cameras`, and the frame's depth maps (reference
// views, any subset of the cameras), used to anchor the appearance samples, or its surface
// points.
struct HeadFrame {
  int frame = 0;
  std::vector<cv::Mat> grey;
  std::vector<cv::Mat> masks;
  const std::vector<DepthMap>* depths = nullptr;
  // Instead of depth maps: the hair's surface points (world, metres; e.g. a tracking
  // template's vertices at its frame). Used where `depths` is null; seen in a view where they
  // face it (no depth test).
  const std::vector<Eigen::Vector3d>* points = nullptr;
};

// The ellipsoid proxy in the head frame: centre (0 at the first frame's anchor), principal
// axes (columns) and semi-axes.
struct HeadProxy {
  Eigen::Vector3d centre_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
  Eigen::Vector3d semi_axes_m = Eigen::Vector3d::Zero();
};

struct HeadStep {
  int frame = 0;
  // world_from_head; nullopt when no view saw the head (every mask empty) or before the
  // first anchor (no depth).
  std::optional<Eigen::Isometry3d> pose;
  double ess_share = 0.0;   // effective sample size / particles, before resampling
  double confidence = 0.0;  // mean NCC of the views at the estimate, clamped to [0, 1]
  int views_used = 0;       // views that weighed the particles
  int views_empty = 0;      // views whose hair mask is empty for the frame
  bool resampled = false;
  bool anchored = false;  // the appearance samples were (re)taken at this frame
  int samples = 0;        // appearance samples of the anchor
  // At the first frame: the views' mean HairFillShare (NaN where no view had hair) and
  // whether the head frame's origin is the sphere's centre (else the centroid).
  double fill_share = std::numeric_limits<double>::quiet_NaN();
  bool sphere_centre = false;
};

class HeadTracker {
 public:
  HeadTracker(const HeadTrackerOptions& options, std::vector<Camera> cameras);

  // The next frame (increasing order).
  HeadStep Track(const HeadFrame& frame);

  bool started() const { return !samples_.empty(); }
  const HeadProxy& proxy() const { return proxy_; }

  // The whole state after the last Track(), so that a resumed run gives the same poses.
  // LoadState throws FormatError naming `source` for another version or corrupt bytes.
  std::string SaveState() const;
  void LoadState(const std::string& bytes, const std::string& source);

 private:
  struct Particle {
    Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();  // rotation vector per frame
    Eigen::Vector3d velocity = Eigen::Vector3d::Zero();          // of the centre, m per frame
  };
  struct Sample {
    Eigen::Vector3d in_head = Eigen::Vector3d::Zero();  // head frame, metres
    std::vector<float> reference;  // band-passed grey per camera; NaN where not seen
  };
  struct ViewSet {  // the samples a view weighs this frame, and their reference levels
    std::vector<int> samples;
    std::vector<float> reference;
  };

  // The frame's surface points: its depth maps' valid pixels (every `stride`-th row and
  // column), else its given points; empty without either.
  static std::vector<Eigen::Vector3d> SurfacePoints(const HeadFrame& frame, int stride);
  // Appearance samples from the frame's surface points at `pose`; false when there are none.
  bool Anchor(const HeadFrame& frame, const std::vector<cv::Mat>& band,
              const Eigen::Isometry3d& world_from_head);
  // Per view: log-likelihood of `particle`, NCC and inside share (NaN where not used).
  double LogLikelihood(const Particle& particle, const std::vector<ViewSet>& views,
                       const std::vector<cv::Mat>& band, const std::vector<cv::Mat>& masks,
                       std::vector<double>* ncc) const;
  std::vector<ViewSet> FacingViews(const Particle& at, const std::vector<cv::Mat>& masks,
                                   int* views_empty) const;
  Particle Estimate() const;
  std::vector<int> ResampleIndices();
  void Resample();

  HeadTrackerOptions options_;
  std::vector<Camera> cameras_;
  Eigen::Vector3d up_;  // minus the cameras' mean image-down direction, world
  std::vector<Sample> samples_;
  HeadProxy proxy_;
  std::vector<Particle> particles_;
  std::vector<double> weights_;      // normalised
  std::vector<Particle> estimates_;  // the last two estimates (oldest first)
  std::mt19937_64 random_;
};

// A world_from_head isometry of a particle-style pose (rotation about the centre).
Eigen::Isometry3d HeadPose(const Eigen::Quaterniond& rotation, const Eigen::Vector3d& centre);

}  // namespace hair4d
