// Motion of the synthetic scene: rigid head motion (yaw and nod, smooth
// sinusoids about a neck pivot) and strand dynamics in which tips lag and sway.
//
// Strand model (exactly inextensible, cheap, deterministic): segment j of a
// strand (from point j to j+1) has a rest direction d_j in the head frame and a
// lag rotation vector e_j (world frame). Its world direction is
//   Exp(e_j) * R_head(t) * d_j,
// with e_j = x_0 + ... + x_j the sum of the bends x_i of the segments up to j,
// each a damped oscillator driven by the head's angular acceleration alpha(t):
//   x_j'' = -k_j x_j - c_j x_j' - g alpha(t),
// k_j falling geometrically from root to tip (scaled per clump), c_j = 2 zeta
// sqrt(k_j), g = lag_gain. For a steady alpha the tip lags by g alpha sum 1/k_j,
// so tips lag more than roots and sway at the low tip frequencies. (The fully
// coupled chain e_j'' = -k_j (e_j - e_{j-1}) - c_j (e_j' - e_{j-1}') - alpha
// cascades 30 resonant filters whose gains multiply; it is not bounded for
// realistic damping, hence the per-segment form.) The bends depend only on a
// strand's stiffness scale and segment count: scales are quantised to
// kStiffnessLevels log-spaced levels and one chain is integrated per (level,
// segment count), so the cost does not grow with the strand count.
// Points are summed from the root, which moves rigidly with the head; a segment
// that would enter the head is turned out of it (its inward component removed),
// never stretched. Semi-implicit Euler with a fixed sub-step; the simulation
// starts `preroll_s` before frame 0 at rest, so frame 0 already shows settled
// motion. Times are seconds, angles radians.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "data/synth/hair_model.h"

namespace hair4d::synth {

// The defaults are the slow preset (peak yaw speed 53 deg/s).
struct HeadMotionOptions {
  double yaw_amplitude_rad = 12.0 * M_PI / 180.0;  // yaw amplitude, rad, [0, 60 deg]
  double yaw_frequency_hz = 0.7;                   // yaw frequency, Hz, [0, 5]
  double nod_amplitude_rad = 5.0 * M_PI / 180.0;   // nod amplitude, rad, [0, 30 deg]
  double nod_frequency_hz = 1.1;                   // nod frequency, Hz, [0, 5]
  double nod_phase_rad = 0.9;                      // nod phase at t = 0, rad, finite
  // Rotation centre (head frame = world frame at rest), near the top of the neck.
  Eigen::Vector3d pivot_m{0.0, -0.09, -0.01};

  void Validate() const;  // OptionsError naming the field
};

// Named head motions: slow = the defaults (yaw 12 deg at 0.7 Hz, nod 5 deg at 1.1 Hz);
// fast = yaw 45 deg at 1 Hz (peak yaw speed 283 deg/s), nod 15 deg at 1.3 Hz.
enum class HeadMotionPreset { kSlow, kFast };
HeadMotionOptions HeadMotionPresetOptions(HeadMotionPreset preset);
// "slow" / "fast"; throws OptionsError naming `field` for other names.
HeadMotionPreset ParseHeadMotionPreset(const std::string& name, const std::string& field);

// World pose and angular rates of the head at time t.
struct HeadState {
  Eigen::Isometry3d world_from_head = Eigen::Isometry3d::Identity();
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();      // rad/s, world
  Eigen::Vector3d angular_acceleration = Eigen::Vector3d::Zero();  // rad/s^2, world
};

// R_head = Ry(yaw) * Rx(nod); analytic rates.
HeadState HeadStateAt(const HeadMotionOptions& motion, double time_s);

struct DynamicsOptions {
  double root_frequency_hz = 14.0;  // natural frequency of the root segment, (0, 60]
  double tip_frequency_hz = 2.0;    // natural frequency of the tip segment, (0, root]
  double damping_ratio = 0.25;      // zeta, (0, 2]
  double lag_gain = 0.5;            // g: share of the head acceleration felt by each bend, [0, 2]
  int substeps_per_frame = 10;      // [1, 100]
  double preroll_s = 1.0;           // simulated time before frame 0, [0, 10]
  double clearance_m = 5e-4;        // points stay this far outside the head, [0, 0.01]

  void Validate() const;
};

// One frame of the scene: head pose and every strand point in world
// coordinates (indexed like HairModel::rest_points).
struct HairFrame {
  double time_s = 0.0;
  Eigen::Isometry3d world_from_head = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Vector3d> points;
};

// Integrates the strand chains forward in time. Advancing only moves forward;
// the result for a given step does not depend on which earlier steps were
// queried. Single-threaded and deterministic.
class StrandSimulator {
 public:
  StrandSimulator(const HairModel& model, const HeadMotionOptions& motion,
                  const DynamicsOptions& dynamics, double frame_rate_hz);

  int substeps_per_frame() const { return dynamics_.substeps_per_frame; }
  double step_s() const { return step_s_; }

  // Scene at simulation step `step` (time step * step_s()); frame k is step
  // k * substeps_per_frame(). `step` must not be smaller than the last one asked.
  HairFrame FrameAtStep(int64_t step);
  HairFrame Frame(int frame) {
    return FrameAtStep(static_cast<int64_t>(frame) * dynamics_.substeps_per_frame);
  }

 private:
  void StepOnce();
  HairFrame Assemble() const;

  struct Chain {
    int segments = 0;
    std::vector<double> k, c;           // per segment
    std::vector<Eigen::Vector3d> x, v;  // per segment, bend and its rate
  };

  const HairModel& model_;
  HeadMotionOptions motion_;
  DynamicsOptions dynamics_;
  double step_s_;
  int64_t current_step_;
  std::vector<Eigen::Vector3d> rest_dir_;  // per segment, head frame, unit
  std::vector<double> rest_len_;           // per segment, metres
  std::vector<int> chain_of_strand_;
  std::vector<Chain> chains_;
};

constexpr int kStiffnessLevels = 64;

// Rotation matrix of a rotation vector (Rodrigues).
Eigen::Matrix3d ExpSo3(const Eigen::Vector3d& rotation_vector);

}  // namespace hair4d::synth
