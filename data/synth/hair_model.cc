#include "data/synth/hair_model.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "core/util/error.h"
#include "data/synth/random.h"

namespace hair4d::synth {
namespace {

constexpr double kRootLift_m = 3e-4;        // roots sit this far above the scalp
constexpr double kMinClearance_m = 5e-4;    // rest points stay this far outside the head
constexpr double kWaveRampLength_m = 0.03;  // waves/curls grow over the first 3 cm

const Eigen::Vector3d kDown(0.0, -1.0, 0.0);
const Eigen::Vector3d kBack(0.0, 0.0, -1.0);

double SmoothStep(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

template <typename T>
std::string Str(const T& v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

struct WaveParams {
  double amplitude_m = 0.0;
  double wavelength_m = 0.1;
  double phase_rad = 0.0;
  double tilt_rad = 0.0;  // rotation of the wave plane about the tangent
};

struct StrandPlan {
  Eigen::Vector3d root;
  Eigen::Vector3d unit;  // root direction on the unit sphere (u = root / axes)
  double length_m = 0.2;
  double height_m = 0.005;  // target height above the scalp
  double comb_back = 0.5;   // how much the strand is combed backwards
  double comb_side = 0.0;   // lateral spread
  WaveParams wave;
};

// Normal used to build a strand's local frame: the head normal at the radial
// projection, made orthogonal to the tangent.
Eigen::Vector3d FrameNormal(const Ellipsoid& head, const Eigen::Vector3d& p,
                            const Eigen::Vector3d& tangent) {
  Eigen::Vector3d n = head.Normal(head.RadialSurfacePoint(p));
  n -= n.dot(tangent) * tangent;
  if (n.norm() < 1e-9) n = tangent.unitOrthogonal();
  return n.normalized();
}

// The strand's path before waves and clumping: it rises from the scalp, lies
// along the head at its target height, combed down and back, and falls freely
// under gravity where the head surface turns away.
std::vector<Eigen::Vector3d> GrowBasePath(const Ellipsoid& head, const StrandPlan& plan,
                                          int points) {
  std::vector<Eigen::Vector3d> path(points);
  const double seg = plan.length_m / (points - 1);
  const Eigen::Vector3d root_normal = head.Normal(plan.root);
  Eigen::Vector3d p = plan.root + kRootLift_m * root_normal;
  path[0] = p;
  const Eigen::Vector3d comb =
      kDown + plan.comb_back * kBack + Eigen::Vector3d(plan.comb_side, 0.0, 0.0);
  Eigen::Vector3d d;
  {
    Eigen::Vector3d tangent = comb - comb.dot(root_normal) * root_normal;
    d = (0.8 * root_normal + tangent.normalized()).normalized();
  }
  for (int j = 1; j < points; ++j) {
    const Eigen::Vector3d nn = head.Normal(head.RadialSurfacePoint(p));
    const double dist = head.ApproxDistance(p);
    const double gn = comb.dot(nn);
    Eigen::Vector3d desired;
    if (gn < 0.0) {
      // Combing direction points into the head: lie along the surface.
      desired = (comb - gn * nn).normalized();
      desired += 2.5 *
                 std::clamp((plan.height_m - dist) / std::max(plan.height_m, 1e-3), -0.5, 1.0) *
                 nn * 0.4;
    } else {
      // The head turns away: hang under gravity, drifting slightly outward.
      Eigen::Vector3d out(nn.x(), 0.0, nn.z());
      desired = kDown + 0.12 * out + 0.05 * Eigen::Vector3d(plan.comb_side, 0.0, 0.0);
      if (dist < plan.height_m) desired += 0.6 * nn;
    }
    desired.normalize();
    const double follow = j < 3 ? 0.45 : 0.3;
    d = (d + follow * (desired - d)).normalized();
    p += seg * d;
    path[j] = p;
  }
  return path;
}

// Displacement of waves (planar sine) or curls (helix) in the strand's local frame.
void ApplyWave(const Ellipsoid& head, HairPreset preset, const WaveParams& wave, double seg_m,
               std::vector<Eigen::Vector3d>* path, std::vector<Eigen::Vector3d>* normals,
               std::vector<Eigen::Vector3d>* binormals) {
  const int n = static_cast<int>(path->size());
  std::vector<Eigen::Vector3d> base = *path;
  normals->resize(n);
  binormals->resize(n);
  for (int j = 0; j < n; ++j) {
    const Eigen::Vector3d tangent =
        (base[std::min(j + 1, n - 1)] - base[std::max(j - 1, 0)]).normalized();
    Eigen::Vector3d nn = FrameNormal(head, base[j], tangent);
    Eigen::Vector3d bn = tangent.cross(nn).normalized();
    // Tilt the wave plane about the tangent.
    const double c = std::cos(wave.tilt_rad), s = std::sin(wave.tilt_rad);
    const Eigen::Vector3d b2 = c * bn + s * nn;
    const Eigen::Vector3d n2 = -s * bn + c * nn;
    (*normals)[j] = n2;
    (*binormals)[j] = b2;
    const double arc = j * seg_m;
    const double total = (n - 1) * seg_m;
    const double ramp = SmoothStep(0.0, kWaveRampLength_m, arc);
    const double phase = 2.0 * M_PI * arc / wave.wavelength_m + wave.phase_rad;
    Eigen::Vector3d disp;
    if (preset == HairPreset::kCurly) {
      const double amp = wave.amplitude_m * ramp * (0.6 + 0.4 * arc / total);
      disp = amp * (std::cos(phase) * b2 + std::sin(phase) * n2);
    } else {
      disp = wave.amplitude_m * ramp * std::sin(phase) * b2;
    }
    (*path)[j] = base[j] + disp;
  }
}

}  // namespace

std::string HairPresetName(HairPreset preset) {
  switch (preset) {
    case HairPreset::kStraight:
      return "straight";
    case HairPreset::kWavy:
      return "wavy";
    case HairPreset::kCurly:
      return "curly";
  }
  return "unknown";
}

int HairOptions::PointsPerStrand() const {
  if (points_per_strand > 0) return points_per_strand;
  return preset == HairPreset::kCurly ? 40 : 32;
}
double HairOptions::MinLength() const { return min_length_m > 0 ? min_length_m : 0.15; }
double HairOptions::MaxLength() const {
  if (max_length_m > 0) return max_length_m;
  return preset == HairPreset::kCurly ? 0.22 : 0.27;
}

void HairOptions::Validate() const {
  auto fail = [](const std::string& field, const std::string& value, const std::string& rule) {
    throw OptionsError("HairOptions." + field, value + " " + rule);
  };
  if (strand_count < 100 || strand_count > 30000)
    fail("strand_count", Str(strand_count), "is outside [100, 30000]");
  if (points_per_strand != 0 && (points_per_strand < 8 || points_per_strand > 64))
    fail("points_per_strand", Str(points_per_strand), "is outside [8, 64] (0 = preset default)");
  if (min_length_m < 0 || (min_length_m != 0 && (min_length_m < 0.05 || min_length_m > 0.5)))
    fail("min_length_m", Str(min_length_m), "is outside [0.05, 0.5] m (0 = preset default)");
  if (max_length_m < 0 || (max_length_m != 0 && (max_length_m < 0.05 || max_length_m > 0.5)))
    fail("max_length_m", Str(max_length_m), "is outside [0.05, 0.5] m (0 = preset default)");
  if (MinLength() > MaxLength())
    fail("min_length_m", Str(MinLength()), "is larger than max_length_m " + Str(MaxLength()));
  if (!(strands_per_clump >= 1 && strands_per_clump <= 500))
    fail("strands_per_clump", Str(strands_per_clump), "is outside [1, 500]");
  if (!(clump_strength >= 0 && clump_strength <= 1))
    fail("clump_strength", Str(clump_strength), "is outside [0, 1]");
  if (!(layer_thickness_m >= 0.002 && layer_thickness_m <= 0.03))
    fail("layer_thickness_m", Str(layer_thickness_m), "is outside [0.002, 0.03] m");
}

bool OnScalp(const Eigen::Vector3d& u) {
  const double threshold = u.z() >= 0.0 ? 0.05 + 0.75 * u.z() : 0.05 + 0.6 * u.z();
  return u.y() > threshold;
}

HairModel GenerateHair(const HairOptions& options, const Ellipsoid& head) {
  options.Validate();
  Random rng(options.seed);
  const int strand_count = options.strand_count;
  const int points = options.PointsPerStrand();

  // Roots: uniform directions on the unit sphere mapped to the ellipsoid,
  // kept where they fall on the scalp.
  std::vector<StrandPlan> plans(strand_count);
  for (int i = 0; i < strand_count; ++i) {
    Eigen::Vector3d u;
    do {
      u = Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal());
      if (u.norm() < 1e-9) continue;
      u.normalize();
    } while (!OnScalp(u));
    plans[i].unit = u;
    plans[i].root = u.cwiseProduct(head.semi_axes_m);
  }

  // Clumps: the first strands are the guides (their roots are random); every
  // strand joins the clump of the nearest guide root.
  const int clump_count =
      std::max(1, static_cast<int>(std::ceil(strand_count / options.strands_per_clump)));
  HairModel model;
  model.head = head;
  model.guide_of_clump.resize(clump_count);
  model.clump_of_strand.resize(strand_count);
  for (int c = 0; c < clump_count; ++c) model.guide_of_clump[c] = c;
  for (int i = 0; i < strand_count; ++i) {
    int best = 0;
    double best_d2 = std::numeric_limits<double>::max();
    for (int c = 0; c < clump_count; ++c) {
      const double d2 = (plans[i].root - plans[c].root).squaredNorm();
      if (d2 < best_d2) {
        best_d2 = d2;
        best = c;
      }
    }
    model.clump_of_strand[i] = i < clump_count ? i : best;
  }

  // Per-clump parameters.
  struct ClumpParams {
    WaveParams wave;
    double length_m;
    double stiffness;
    Eigen::Vector3f albedo;
  };
  const Eigen::Vector3f base_albedo(0.30f, 0.18f, 0.10f);
  std::vector<ClumpParams> clumps(clump_count);
  for (int c = 0; c < clump_count; ++c) {
    ClumpParams& cp = clumps[c];
    switch (options.preset) {
      case HairPreset::kStraight:
        cp.wave.amplitude_m = rng.Uniform(0.0008, 0.002);
        cp.wave.wavelength_m = rng.Uniform(0.10, 0.16);
        break;
      case HairPreset::kWavy:
        cp.wave.amplitude_m = rng.Uniform(0.003, 0.006);
        cp.wave.wavelength_m = rng.Uniform(0.05, 0.08);
        break;
      case HairPreset::kCurly:
        cp.wave.amplitude_m = rng.Uniform(0.005, 0.008);
        cp.wave.wavelength_m = rng.Uniform(0.022, 0.032);
        break;
    }
    cp.wave.phase_rad = rng.Uniform(0.0, 2.0 * M_PI);
    cp.wave.tilt_rad = rng.Uniform(-0.5, 0.5);
    cp.length_m = rng.Uniform(options.MinLength(), options.MaxLength());
    cp.stiffness = rng.Uniform(0.7, 1.4);
    const float shade = static_cast<float>(1.0 + 0.12 * rng.Normal());
    const float warm = static_cast<float>(0.05 * rng.Normal());
    cp.albedo = base_albedo.cwiseProduct(Eigen::Vector3f(1.0f + warm, 1.0f, 1.0f - warm)) * shade;
  }

  // Per-strand plans.
  for (int i = 0; i < strand_count; ++i) {
    StrandPlan& plan = plans[i];
    const ClumpParams& cp = clumps[model.clump_of_strand[i]];
    const bool guide = i < clump_count;
    plan.length_m = guide ? cp.length_m
                          : std::clamp(cp.length_m * rng.Uniform(0.85, 1.05), options.MinLength(),
                                       options.MaxLength());
    // Heights: many strands near the scalp, fewer at the top of the layer.
    plan.height_m = 0.001 + (options.layer_thickness_m - 0.001) * std::pow(rng.Uniform(), 0.8);
    plan.comb_back = 0.35 + 1.6 * std::max(0.0, plan.unit.z()) + 0.15 * rng.Normal();
    plan.comb_side = 0.45 * plan.unit.x() + 0.05 * rng.Normal();
    plan.wave = cp.wave;
    if (!guide) {
      plan.wave.phase_rad += 0.12 * rng.Normal();
      plan.wave.amplitude_m *= rng.Uniform(0.85, 1.15);
      plan.wave.wavelength_m *= rng.Uniform(0.95, 1.05);
    }
  }

  // Guides first (followers need them), then followers.
  std::vector<std::vector<Eigen::Vector3d>> paths(strand_count);
  std::vector<std::vector<Eigen::Vector3d>> normals(strand_count), binormals(strand_count);
  for (int i = 0; i < strand_count; ++i) {
    paths[i] = GrowBasePath(head, plans[i], points);
    ApplyWave(head, options.preset, plans[i].wave, plans[i].length_m / (points - 1), &paths[i],
              &normals[i], &binormals[i]);
  }
  for (int i = clump_count; i < strand_count; ++i) {
    const int g = model.guide_of_clump[model.clump_of_strand[i]];
    const double strength = options.clump_strength * rng.Uniform(0.65, 1.0);
    const double radius = rng.Uniform(0.0005, 0.0035);
    const double angle = rng.Uniform(0.0, 2.0 * M_PI);
    for (int j = 1; j < points; ++j) {
      const double u = static_cast<double>(j) / (points - 1);
      const double w = strength * std::pow(u, 0.7);
      const Eigen::Vector3d offset =
          radius * (std::cos(angle) * binormals[g][j] + std::sin(angle) * normals[g][j]);
      paths[i][j] = (1.0 - w) * paths[i][j] + w * (paths[g][j] + offset);
    }
  }

  // Keep the rest shape outside the head, then pack.
  model.offsets.resize(strand_count + 1);
  model.rest_points.reserve(static_cast<size_t>(strand_count) * points);
  model.strand_albedo.resize(strand_count);
  model.strand_width_scale.resize(strand_count);
  model.strand_stiffness_scale.resize(strand_count);
  const Ellipsoid clearance = head.Inflated(kMinClearance_m);
  for (int i = 0; i < strand_count; ++i) {
    model.offsets[i] = static_cast<int>(model.rest_points.size());
    for (int j = 0; j < points; ++j) {
      Eigen::Vector3d p = paths[i][j];
      if (j > 0 && clearance.Contains(p)) p = clearance.RadialSurfacePoint(p);
      model.rest_points.push_back(p);
    }
    const ClumpParams& cp = clumps[model.clump_of_strand[i]];
    const float jitter = static_cast<float>(1.0 + 0.07 * rng.Normal());
    model.strand_albedo[i] = (cp.albedo * jitter).cwiseMax(0.02f).cwiseMin(0.9f);
    model.strand_width_scale[i] = static_cast<float>(rng.Uniform(0.55, 1.45));
    model.strand_stiffness_scale[i] = static_cast<float>(cp.stiffness * rng.Uniform(0.9, 1.1));
  }
  model.offsets[strand_count] = static_cast<int>(model.rest_points.size());
  return model;
}

}  // namespace hair4d::synth
