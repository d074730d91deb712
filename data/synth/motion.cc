#include "data/synth/motion.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <map>
#include <sstream>

#include "core/util/error.h"

namespace hair4d::synth {
namespace {

void Check(bool ok, const std::string& field, double value, const std::string& rule) {
  if (ok) return;
  std::ostringstream s;
  s << value << " " << rule;
  throw OptionsError(field, s.str());
}

constexpr double kMaxYawAmplitude_rad = 60.0 * M_PI / 180.0;
constexpr double kMaxNodAmplitude_rad = 30.0 * M_PI / 180.0;
// Outward bias added per push-out iteration (see Assemble).
constexpr double kPushOutBias[4] = {0.02, 0.1, 0.4, 2.0};

}  // namespace

void HeadMotionOptions::Validate() const {
  Check(yaw_amplitude_rad >= 0 && yaw_amplitude_rad <= kMaxYawAmplitude_rad,
        "HeadMotionOptions.yaw_amplitude_rad", yaw_amplitude_rad, "is outside [0, 60 deg]");
  Check(nod_amplitude_rad >= 0 && nod_amplitude_rad <= kMaxNodAmplitude_rad,
        "HeadMotionOptions.nod_amplitude_rad", nod_amplitude_rad, "is outside [0, 30 deg]");
  Check(yaw_frequency_hz >= 0 && yaw_frequency_hz <= 5, "HeadMotionOptions.yaw_frequency_hz",
        yaw_frequency_hz, "is outside [0, 5] Hz");
  Check(nod_frequency_hz >= 0 && nod_frequency_hz <= 5, "HeadMotionOptions.nod_frequency_hz",
        nod_frequency_hz, "is outside [0, 5] Hz");
  Check(std::isfinite(nod_phase_rad), "HeadMotionOptions.nod_phase_rad", nod_phase_rad,
        "is not finite");
  Check(pivot_m.allFinite() && pivot_m.norm() < 0.5, "HeadMotionOptions.pivot_m", pivot_m.norm(),
        "(norm) is not finite or not below 0.5 m");
}

HeadMotionOptions HeadMotionPresetOptions(HeadMotionPreset preset) {
  HeadMotionOptions m;
  if (preset == HeadMotionPreset::kFast) {
    m.yaw_amplitude_rad = 45.0 * M_PI / 180.0;
    m.yaw_frequency_hz = 1.0;
    m.nod_amplitude_rad = 15.0 * M_PI / 180.0;
    m.nod_frequency_hz = 1.3;
  }
  return m;
}

HeadMotionPreset ParseHeadMotionPreset(const std::string& name, const std::string& field) {
  if (name == "slow") return HeadMotionPreset::kSlow;
  if (name == "fast") return HeadMotionPreset::kFast;
  throw OptionsError(field, "'" + name + "' is not one of slow, fast");
}

void DynamicsOptions::Validate() const {
  Check(root_frequency_hz > 0 && root_frequency_hz <= 60, "DynamicsOptions.root_frequency_hz",
        root_frequency_hz, "is outside (0, 60] Hz");
  Check(tip_frequency_hz > 0 && tip_frequency_hz <= root_frequency_hz,
        "DynamicsOptions.tip_frequency_hz", tip_frequency_hz, "is outside (0, root_frequency_hz]");
  Check(damping_ratio > 0 && damping_ratio <= 2, "DynamicsOptions.damping_ratio", damping_ratio,
        "is outside (0, 2]");
  Check(lag_gain >= 0 && lag_gain <= 2, "DynamicsOptions.lag_gain", lag_gain, "is outside [0, 2]");
  Check(substeps_per_frame >= 1 && substeps_per_frame <= 100, "DynamicsOptions.substeps_per_frame",
        substeps_per_frame, "is outside [1, 100]");
  Check(preroll_s >= 0 && preroll_s <= 10, "DynamicsOptions.preroll_s", preroll_s,
        "is outside [0, 10] s");
  Check(clearance_m >= 0 && clearance_m <= 0.01, "DynamicsOptions.clearance_m", clearance_m,
        "is outside [0, 0.01] m");
}

Eigen::Matrix3d ExpSo3(const Eigen::Vector3d& w) {
  const double theta = w.norm();
  if (theta < 1e-12) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(theta, w / theta).toRotationMatrix();
}

HeadState HeadStateAt(const HeadMotionOptions& m, double t) {
  const double wy = 2.0 * M_PI * m.yaw_frequency_hz;
  const double wn = 2.0 * M_PI * m.nod_frequency_hz;
  const double yaw = m.yaw_amplitude_rad * std::sin(wy * t);
  const double yaw_d = m.yaw_amplitude_rad * wy * std::cos(wy * t);
  const double yaw_dd = -m.yaw_amplitude_rad * wy * wy * std::sin(wy * t);
  const double nod = m.nod_amplitude_rad * std::sin(wn * t + m.nod_phase_rad);
  const double nod_d = m.nod_amplitude_rad * wn * std::cos(wn * t + m.nod_phase_rad);
  const double nod_dd = -m.nod_amplitude_rad * wn * wn * std::sin(wn * t + m.nod_phase_rad);
  const Eigen::Matrix3d ry = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Matrix3d rx = Eigen::AngleAxisd(nod, Eigen::Vector3d::UnitX()).toRotationMatrix();
  HeadState s;
  const Eigen::Matrix3d r = ry * rx;
  s.world_from_head.linear() = r;
  s.world_from_head.translation() = m.pivot_m - r * m.pivot_m;
  const Eigen::Vector3d ey = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d ex_w = ry * Eigen::Vector3d::UnitX();
  s.angular_velocity = yaw_d * ey + nod_d * ex_w;
  s.angular_acceleration = yaw_dd * ey + nod_dd * ex_w + nod_d * yaw_d * ey.cross(ex_w);
  return s;
}

StrandSimulator::StrandSimulator(const HairModel& model, const HeadMotionOptions& motion,
                                 const DynamicsOptions& dynamics, double frame_rate_hz)
    : model_(model), motion_(motion), dynamics_(dynamics) {
  motion_.Validate();
  dynamics_.Validate();
  if (!(frame_rate_hz > 0 && frame_rate_hz <= 10000))
    throw OptionsError("frame_rate_hz", std::to_string(frame_rate_hz) + " is outside (0, 10000]");
  step_s_ = 1.0 / (frame_rate_hz * dynamics_.substeps_per_frame);
  current_step_ = -static_cast<int64_t>(std::llround(dynamics_.preroll_s / step_s_));
  const int points = model.PointCount();
  rest_dir_.resize(points);
  rest_len_.resize(points, 0.0);
  const double k_root = std::pow(2.0 * M_PI * dynamics_.root_frequency_hz, 2);
  const double k_tip = std::pow(2.0 * M_PI * dynamics_.tip_frequency_hz, 2);
  // Stiffness scale range covered by the levels (log-spaced).
  constexpr double kScaleLo = 0.5, kScaleHi = 2.0;
  std::map<std::pair<int, int>, int> chain_index;  // (level, segments) -> chain
  chain_of_strand_.resize(model.StrandCount());
  // Segment j of strand i is stored at index offsets[i] + j (the last point of
  // each strand has no segment; its entry stays unused).
  for (int i = 0; i < model.StrandCount(); ++i) {
    const int begin = model.offsets[i];
    const int segments = model.StrandSize(i) - 1;
    for (int j = 0; j < segments; ++j) {
      const Eigen::Vector3d d = model.rest_points[begin + j + 1] - model.rest_points[begin + j];
      rest_len_[begin + j] = d.norm();
      rest_dir_[begin + j] = d / d.norm();
    }
    const double scale = std::clamp<double>(model.strand_stiffness_scale[i], kScaleLo, kScaleHi);
    const int level = static_cast<int>(std::lround(
        std::log(scale / kScaleLo) / std::log(kScaleHi / kScaleLo) * (kStiffnessLevels - 1)));
    const auto key = std::make_pair(level, segments);
    auto it = chain_index.find(key);
    if (it == chain_index.end()) {
      Chain chain;
      chain.segments = segments;
      const double level_scale =
          kScaleLo *
          std::pow(kScaleHi / kScaleLo, static_cast<double>(level) / (kStiffnessLevels - 1));
      for (int j = 0; j < segments; ++j) {
        const double u = segments > 1 ? static_cast<double>(j) / (segments - 1) : 0.0;
        const double k = k_root * std::pow(k_tip / k_root, u) * level_scale;
        chain.k.push_back(k);
        chain.c.push_back(2.0 * dynamics_.damping_ratio * std::sqrt(k));
      }
      chain.x.assign(segments, Eigen::Vector3d::Zero());
      chain.v.assign(segments, Eigen::Vector3d::Zero());
      it = chain_index.emplace(key, static_cast<int>(chains_.size())).first;
      chains_.push_back(std::move(chain));
    }
    chain_of_strand_[i] = it->second;
  }
}

void StrandSimulator::StepOnce() {
  // Drive with the head's angular acceleration at the start of the step.
  const HeadState head = HeadStateAt(motion_, current_step_ * step_s_);
  const Eigen::Vector3d alpha = head.angular_acceleration;
  const double dt = step_s_;
  const Eigen::Vector3d drive = dynamics_.lag_gain * alpha;
  for (Chain& chain : chains_) {
    for (int j = 0; j < chain.segments; ++j) {
      const Eigen::Vector3d acc = -chain.k[j] * chain.x[j] - chain.c[j] * chain.v[j] - drive;
      chain.v[j] += dt * acc;
      chain.x[j] += dt * chain.v[j];
    }
  }
  ++current_step_;
}

HairFrame StrandSimulator::Assemble() const {
  HairFrame frame;
  frame.time_s = current_step_ * step_s_;
  const HeadState head = HeadStateAt(motion_, frame.time_s);
  frame.world_from_head = head.world_from_head;
  const Eigen::Matrix3d r = head.world_from_head.linear();
  const Eigen::Matrix3d r_t = r.transpose();
  const Ellipsoid clearance = model_.head.Inflated(dynamics_.clearance_m);
  frame.points.resize(model_.PointCount());
  // Exp(e) per chain segment, shared by the strands of the chain.
  std::vector<std::vector<Eigen::Matrix3d>> rotations(chains_.size());
  for (size_t c = 0; c < chains_.size(); ++c) {
    Eigen::Vector3d e = Eigen::Vector3d::Zero();
    for (int j = 0; j < chains_[c].segments; ++j) {
      e += chains_[c].x[j];
      rotations[c].push_back(ExpSo3(e));
    }
  }
  for (int i = 0; i < model_.StrandCount(); ++i) {
    const int begin = model_.offsets[i];
    const int count = model_.StrandSize(i);
    // Work in the head frame (the head is the obstacle), then map to world.
    Eigen::Vector3d p = model_.rest_points[begin];
    frame.points[begin] = head.world_from_head * p;
    for (int j = 0; j + 1 < count; ++j) {
      const int s = begin + j;
      // Head-frame direction of Exp(e) * R * d: R^T Exp(e) R d.
      const Eigen::Vector3d dir = r_t * (rotations[chain_of_strand_[i]][j] * (r * rest_dir_[s]));
      Eigen::Vector3d q = p + rest_len_[s] * dir;
      // Entering the head: remove the inward part of the direction (plus a
      // growing outward bias), which is continuous in the direction and keeps
      // the segment length.
      for (int iter = 0; iter < 4 && clearance.Contains(q); ++iter) {
        const Eigen::Vector3d n = model_.head.Normal(model_.head.RadialSurfacePoint(p));
        const double inward = std::min(0.0, dir.dot(n));
        const Eigen::Vector3d pushed = dir - inward * n + kPushOutBias[iter] * n;
        q = p + rest_len_[s] * pushed.normalized();
      }
      p = q;
      frame.points[begin + j + 1] = head.world_from_head * p;
    }
  }
  return frame;
}

HairFrame StrandSimulator::FrameAtStep(int64_t step) {
  assert(step >= current_step_);
  while (current_step_ < step) StepOnce();
  return Assemble();
}

}  // namespace hair4d::synth
