#include "data/synth/renderer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "core/util/error.h"
#include "core/util/parallel_for.h"
#include "data/synth/random.h"

namespace hair4d::synth {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNearPlane_m = 0.02f;
constexpr float kMinHalfWidthSubsamples = 0.5f;  // thinner capsules would break up
constexpr float kTipTaper = 0.45f;               // width loss from root to tip
constexpr float kHeadShadowTransmittance = 0.12f;
constexpr float kAmbientOcclusionScale = 0.35f;  // AO optical depth per shadow optical depth
constexpr float kGamma = 2.2f;

// Highlight model (Scheuermann's shifted Kajiya-Kay lobes).
constexpr float kPrimaryShift = 0.12f;
constexpr float kSecondaryShift = -0.18f;
constexpr float kPrimaryExponent = 80.0f;
constexpr float kSecondaryExponent = 24.0f;
constexpr float kPrimaryStrength = 0.11f;
constexpr float kSecondaryStrength = 0.12f;

const Eigen::Vector3f kSkinAlbedo(0.62f, 0.36f, 0.26f);
const Eigen::Vector3f kScalpAlbedo(0.10f, 0.05f, 0.03f);
const Eigen::Vector3f kSkyColor(0.85f, 0.9f, 1.0f);

float SmoothStep(float e0, float e1, float x) {
  const float t = std::clamp((x - e0) / (e1 - e0), 0.0f, 1.0f);
  return t * t * (3.0f - 2.0f * t);
}

template <typename T>
std::string Str(const T& v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

int ThreadCount(const RenderOptions& options) {
  return options.threads > 0 ? options.threads : HardwareThreads();
}

// --- Shadow grid --------------------------------------------------------------

struct Grid {
  Eigen::Vector3f origin;
  float voxel;
  Eigen::Vector3i size;
  int Index(int x, int y, int z) const { return (z * size.y() + y) * size.x() + x; }
  int Count() const { return size.x() * size.y() * size.z(); }
};

// Trilinear sample of `values` at world point p (clamped to the grid).
float SampleTrilinear(const Grid& g, const std::vector<float>& values, const Eigen::Vector3f& p) {
  const Eigen::Vector3f q = (p - g.origin) / g.voxel - Eigen::Vector3f::Constant(0.5f);
  int i0[3];
  float f[3];
  for (int a = 0; a < 3; ++a) {
    const float c = std::clamp(q[a], 0.0f, static_cast<float>(g.size[a] - 1) - 1e-3f);
    i0[a] = static_cast<int>(c);
    f[a] = c - i0[a];
  }
  float result = 0.0f;
  for (int dz = 0; dz < 2; ++dz) {
    for (int dy = 0; dy < 2; ++dy) {
      for (int dx = 0; dx < 2; ++dx) {
        const int x = std::min(i0[0] + dx, g.size.x() - 1);
        const int y = std::min(i0[1] + dy, g.size.y() - 1);
        const int z = std::min(i0[2] + dz, g.size.z() - 1);
        const float w = (dx ? f[0] : 1 - f[0]) * (dy ? f[1] : 1 - f[1]) * (dz ? f[2] : 1 - f[2]);
        result += w * values[g.Index(x, y, z)];
      }
    }
  }
  return result;
}

Grid GridOf(const HairShading& s) { return Grid{s.grid_origin, s.voxel_m, s.grid_size}; }

// --- Background ---------------------------------------------------------------

// Linear RGB of the backdrop seen along world direction `dir` (unit): a
// vertical gradient and a few broad colour blobs; no fine or oriented texture.
Eigen::Vector3f Background(const Eigen::Vector3f& dir) {
  const float up = 0.5f + 0.5f * dir.y();
  Eigen::Vector3f c = (1.0f - up) * Eigen::Vector3f(0.05f, 0.07f, 0.09f) +
                      up * Eigen::Vector3f(0.22f, 0.26f, 0.30f);
  const float t1 =
      std::sin(3.1f * dir.x() + 1.3f) * std::cos(2.3f * dir.y() - 0.4f + 1.7f * dir.z());
  const float t2 = std::sin(5.3f * dir.x() - 2.2f + 3.7f * dir.y() + 2.1f * dir.z());
  const float t3 =
      std::cos(4.1f * dir.y() + 0.8f) * std::sin(2.2f * dir.z() + 2.9f * dir.x() + 0.5f);
  c += 0.05f * t1 * Eigen::Vector3f(0.6f, 1.0f, 0.8f) +
       0.03f * t2 * Eigen::Vector3f(0.3f, 0.6f, 1.0f) +
       0.04f * t3 * Eigen::Vector3f(0.9f, 0.7f, 1.0f);
  return c.cwiseMax(0.005f);
}

// --- Gamma / output -------------------------------------------------------------

class GammaTable {
 public:
  GammaTable() {
    for (int i = 0; i < kSize; ++i)
      table_[i] = 255.0f * std::pow(static_cast<float>(i) / (kSize - 1), 1.0f / kGamma);
  }
  float Encode(float linear) const {
    const float x = std::clamp(linear, 0.0f, 1.0f) * (kSize - 1);
    const int i = std::min(static_cast<int>(x), kSize - 2);
    const float f = x - i;
    return table_[i] * (1 - f) + table_[i + 1] * f;
  }

 private:
  static constexpr int kSize = 4096;
  std::array<float, kSize> table_;
};

const GammaTable& Gamma() {
  static const GammaTable table;
  return table;
}

// Noise of one channel correlated over a few pixels: white noise blurred by a Gaussian of
// `grain_px` (> 0) and rescaled to unit standard deviation.
cv::Mat GrainyNoise(int width, int height, double grain_px, Random* rng) {
  cv::Mat n(height, width, CV_32F);
  for (int y = 0; y < height; ++y) {
    float* row = n.ptr<float>(y);
    for (int x = 0; x < width; ++x) row[x] = static_cast<float>(rng->Normal());
  }
  const int radius = static_cast<int>(std::ceil(3 * grain_px));
  const cv::Mat k = cv::getGaussianKernel(2 * radius + 1, grain_px, CV_64F);
  // A separable kernel k x k leaves white noise with standard deviation sum(k_i^2).
  const double std_after = k.dot(k);
  cv::Mat blurred;
  cv::sepFilter2D(n, blurred, CV_32F, k, k, cv::Point(-1, -1), 0, cv::BORDER_REFLECT);
  return blurred * (1.0 / std_after);
}

// Adds noise, encodes and writes a linear float image (3 channels, RGB) as BGR 8-bit.
cv::Mat EncodeColor(const std::vector<Eigen::Vector3f>& linear, int width, int height,
                    const RenderOptions& options, uint32_t noise_seed) {
  cv::Mat out(height, width, CV_8UC3);
  Random rng(noise_seed);
  const GammaTable& gamma = Gamma();
  const double sigma = options.noise_sigma;
  const bool grain = sigma > 0 && options.noise_grain_px > 0;
  std::array<cv::Mat, 3> field;
  if (grain)
    for (cv::Mat& f : field) f = GrainyNoise(width, height, options.noise_grain_px, &rng);
  for (int y = 0; y < height; ++y) {
    cv::Vec3b* row = out.ptr<cv::Vec3b>(y);
    for (int x = 0; x < width; ++x) {
      const Eigen::Vector3f& c = linear[static_cast<size_t>(y) * width + x];
      for (int ch = 0; ch < 3; ++ch) {
        float v = gamma.Encode(c[ch]);
        if (grain)
          v += static_cast<float>(sigma * field[ch].at<float>(y, x));
        else if (sigma > 0)
          v += static_cast<float>(sigma * rng.Normal());
        row[x][2 - ch] = static_cast<uchar>(std::clamp(std::lround(v), 0L, 255L));
      }
    }
  }
  return out;
}

// --- Per-view rasterisation -----------------------------------------------------

struct Subsamples {
  int width = 0, height = 0;  // subsample grid
  std::vector<float> z;
  std::vector<int> id;  // 0 none, -1 head, >0 strand id + 1
  std::vector<Eigen::Vector3f> color;
  std::vector<float> theta;

  void Reset(int w, int h) {
    width = w;
    height = h;
    const size_t n = static_cast<size_t>(w) * h;
    z.assign(n, kInf);
    id.assign(n, 0);
    color.resize(n);
    theta.assign(n, 0.0f);
  }
};

// Ray direction in world for subsample (X, Y) of the supersampled grid.
struct RayMaker {
  const Camera& cam;
  int ss;
  Eigen::Matrix3d r_t;
  bool distorted;
  Eigen::Vector3d Dir(int X, int Y) const {
    const double u = (X - (ss - 1) * 0.5) / ss;
    const double v = (Y - (ss - 1) * 0.5) / ss;
    if (!distorted) return {(u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0};
    const Eigen::Vector2d n = cam.Normalize({u, v});
    return {n.x(), n.y(), 1.0};
  }
};

void RasterizeHead(const Camera& cam, const HairModel& model, const PreparedFrame& pf,
                   const RenderOptions& options, int ss, Subsamples* buf) {
  const Eigen::Isometry3d head_from_world = pf.frame.world_from_head.inverse();
  const Eigen::Matrix3d r_t = cam.R.transpose();
  const Eigen::Vector3d centre_in_head = head_from_world * cam.Center();
  const Eigen::Matrix3d head_rot_t = head_from_world.linear();
  const Ellipsoid& head = model.head;
  // Bounding box of the projected ellipsoid (box corners), else the whole image.
  int x0 = 0, y0 = 0, x1 = buf->width - 1, y1 = buf->height - 1;
  {
    double minx = 1e30, miny = 1e30, maxx = -1e30, maxy = -1e30;
    bool ok = true;
    for (int c = 0; c < 8 && ok; ++c) {
      const Eigen::Vector3d corner((c & 1 ? 1 : -1) * head.semi_axes_m.x(),
                                   (c & 2 ? 1 : -1) * head.semi_axes_m.y(),
                                   (c & 4 ? 1 : -1) * head.semi_axes_m.z());
      const Eigen::Vector3d pc = cam.CamFromWorld(pf.frame.world_from_head * corner);
      if (pc.z() < kNearPlane_m) {
        ok = false;
        break;
      }
      const Eigen::Vector2d px = cam.ProjectCam(pc);
      minx = std::min(minx, px.x());
      maxx = std::max(maxx, px.x());
      miny = std::min(miny, px.y());
      maxy = std::max(maxy, px.y());
    }
    if (ok) {
      const double m = cam.HasDistortion() ? 20.0 : 2.0;
      x0 = std::max(0, static_cast<int>(std::floor((minx - m) * ss)));
      y0 = std::max(0, static_cast<int>(std::floor((miny - m) * ss)));
      x1 = std::min(buf->width - 1, static_cast<int>(std::ceil((maxx + m) * ss + ss)));
      y1 = std::min(buf->height - 1, static_cast<int>(std::ceil((maxy + m) * ss + ss)));
    }
  }
  const RayMaker rays{cam, ss, r_t, cam.HasDistortion()};
  const Grid grid = GridOf(pf.shading);
  const int lights = static_cast<int>(options.lights.size());
  const Eigen::Vector3f cam_centre = cam.Center().cast<float>();
  for (int Y = y0; Y <= y1; ++Y) {
    for (int X = x0; X <= x1; ++X) {
      const Eigen::Vector3d d_cam = rays.Dir(X, Y);
      const Eigen::Vector3d d_world = r_t * d_cam;
      const Eigen::Vector3d d_head = head_rot_t * d_world;
      const std::optional<double> s = head.Intersect(centre_in_head, d_head, 1e-3);
      if (!s) continue;
      const size_t idx = static_cast<size_t>(Y) * buf->width + X;
      buf->z[idx] = static_cast<float>(*s);  // d_cam.z == 1, so s is the depth
      buf->id[idx] = -1;
      const Eigen::Vector3d p_head = centre_in_head + *s * d_head;
      const Eigen::Vector3f n =
          (pf.frame.world_from_head.linear() * head.Normal(p_head)).cast<float>();
      const Eigen::Vector3f p = (pf.frame.world_from_head * p_head).cast<float>();
      const Eigen::Vector3f v = (cam_centre - p).normalized();
      const Eigen::Vector3d u_sphere = p_head.cwiseQuotient(head.semi_axes_m).normalized();
      const double threshold =
          u_sphere.z() >= 0.0 ? 0.05 + 0.75 * u_sphere.z() : 0.05 + 0.6 * u_sphere.z();
      const float scalp = SmoothStep(-0.08f, 0.02f, static_cast<float>(u_sphere.y() - threshold));
      const Eigen::Vector3f albedo = (1 - scalp) * kSkinAlbedo + scalp * kScalpAlbedo;
      Eigen::Vector3f c = albedo.cwiseProduct(kSkyColor) * static_cast<float>(options.ambient) *
                          (0.6f + 0.4f * std::max(0.0f, n.y() * 0.5f + 0.5f));
      for (int l = 0; l < lights; ++l) {
        const Eigen::Vector3f L = options.lights[l].direction.cast<float>();
        const float nl = n.dot(L);
        if (nl <= 0) continue;
        const float t = SampleTrilinear(grid, pf.shading.light_transmittance[l], p);
        const Eigen::Vector3f h = (L + v).normalized();
        const float spec = 0.05f * std::pow(std::max(0.0f, n.dot(h)), 30.0f) * (1 - scalp);
        c += (albedo * nl + Eigen::Vector3f::Constant(spec)).cwiseProduct(options.lights[l].color) *
             t;
      }
      buf->color[idx] = c;
    }
  }
}

struct ProjectedVertex {
  float x, y, z;  // subsample coordinates and depth
  bool valid;
};

void DrawSegment(const ProjectedVertex& a, const ProjectedVertex& b, const Eigen::Vector3f& ca,
                 const Eigen::Vector3f& cb, float hw, int id, Subsamples* buf) {
  const float dx = b.x - a.x, dy = b.y - a.y;
  const float len2 = dx * dx + dy * dy;
  const float hw2 = hw * hw;
  float theta = std::atan2(dy, dx);
  if (theta < 0) theta += static_cast<float>(M_PI);
  if (theta >= static_cast<float>(M_PI)) theta -= static_cast<float>(M_PI);
  const int W = buf->width, H = buf->height;
  const int minx = std::max(0, static_cast<int>(std::ceil(std::min(a.x, b.x) - hw)));
  const int maxx = std::min(W - 1, static_cast<int>(std::floor(std::max(a.x, b.x) + hw)));
  const int miny = std::max(0, static_cast<int>(std::ceil(std::min(a.y, b.y) - hw)));
  const int maxy = std::min(H - 1, static_cast<int>(std::floor(std::max(a.y, b.y) + hw)));
  if (minx > maxx || miny > maxy) return;
  auto fragment = [&](int X, int Y) {
    const float px = X - a.x, py = Y - a.y;
    const float t = len2 > 1e-12f ? std::clamp((px * dx + py * dy) / len2, 0.0f, 1.0f) : 0.0f;
    const float ex = px - t * dx, ey = py - t * dy;
    if (ex * ex + ey * ey > hw2) return;
    const float z = a.z + t * (b.z - a.z);
    const size_t idx = static_cast<size_t>(Y) * W + X;
    if (z >= buf->z[idx]) return;
    buf->z[idx] = z;
    buf->id[idx] = id;
    buf->color[idx] = ca + t * (cb - ca);
    buf->theta[idx] = theta;
  };
  const float len = std::sqrt(len2);
  if (std::fabs(dx) >= std::fabs(dy)) {
    const float ext = (std::fabs(dx) > 1e-6f ? hw * len / std::fabs(dx) : hw) + 1e-3f;
    for (int X = minx; X <= maxx; ++X) {
      const float t = std::fabs(dx) > 1e-6f ? std::clamp((X - a.x) / dx, 0.0f, 1.0f) : 0.0f;
      const float yc = a.y + t * dy;
      const int ya = std::max(miny, static_cast<int>(std::ceil(yc - ext)));
      const int yb = std::min(maxy, static_cast<int>(std::floor(yc + ext)));
      for (int Y = ya; Y <= yb; ++Y) fragment(X, Y);
    }
  } else {
    const float ext = hw * len / std::fabs(dy) + 1e-3f;
    for (int Y = miny; Y <= maxy; ++Y) {
      const float t = std::clamp((Y - a.y) / dy, 0.0f, 1.0f);
      const float xc = a.x + t * dx;
      const int xa = std::max(minx, static_cast<int>(std::ceil(xc - ext)));
      const int xb = std::min(maxx, static_cast<int>(std::floor(xc + ext)));
      for (int X = xa; X <= xb; ++X) fragment(X, Y);
    }
  }
}

// View-dependent strand colour at point `k` (linear RGB).
Eigen::Vector3f ShadeStrandPoint(const HairModel& model, const PreparedFrame& pf,
                                 const RenderOptions& options, int strand, int k,
                                 const Eigen::Vector3f& view_dir) {
  const HairShading& sh = pf.shading;
  const Eigen::Vector3f& T = sh.tangent[k];
  const Eigen::Vector3f& N = sh.normal[k];
  const Eigen::Vector3f& albedo = model.strand_albedo[strand];
  const Eigen::Vector3f albedo_lin(std::pow(albedo.x(), kGamma), std::pow(albedo.y(), kGamma),
                                   std::pow(albedo.z(), kGamma));
  const Eigen::Vector3f tint = albedo / albedo.maxCoeff();
  const Eigen::Vector3f t1 = (T + kPrimaryShift * N).normalized();
  const Eigen::Vector3f t2 = (T + kSecondaryShift * N).normalized();
  const int lights = static_cast<int>(options.lights.size());
  Eigen::Vector3f c = albedo_lin.cwiseProduct(kSkyColor) * static_cast<float>(options.ambient) *
                      sh.ambient_occlusion[k];
  for (int l = 0; l < lights; ++l) {
    const float vis = sh.light_visibility[static_cast<size_t>(k) * lights + l];
    if (vis <= 1e-4f) continue;
    const Eigen::Vector3f L = options.lights[l].direction.cast<float>();
    const float tl = T.dot(L);
    const float diffuse = std::sqrt(std::max(0.0f, 1 - tl * tl)) *
                          (0.25f + 0.75f * std::clamp(0.5f + 0.5f * N.dot(L), 0.0f, 1.0f));
    const Eigen::Vector3f h = (L + view_dir).normalized();
    const float h1 = t1.dot(h), h2 = t2.dot(h);
    const float s1 = std::pow(std::sqrt(std::max(0.0f, 1 - h1 * h1)), kPrimaryExponent);
    const float s2 = std::pow(std::sqrt(std::max(0.0f, 1 - h2 * h2)), kSecondaryExponent);
    const float facing =
        SmoothStep(-0.3f, 0.3f, N.dot(L)) * SmoothStep(-0.4f, 0.2f, N.dot(view_dir));
    const Eigen::Vector3f spec = (kPrimaryStrength * s1 * Eigen::Vector3f(1.0f, 0.97f, 0.92f) +
                                  kSecondaryStrength * s2 * tint) *
                                 facing;
    c += (albedo_lin * diffuse + spec).cwiseProduct(options.lights[l].color) * vis;
  }
  return c;
}

void RasterizeHair(const Camera& cam, const HairModel& model, const PreparedFrame& pf,
                   const RenderOptions& options, int ss, Subsamples* buf) {
  const int n = model.PointCount();
  std::vector<ProjectedVertex> proj(n);
  std::vector<Eigen::Vector3f> color(n);
  const Eigen::Vector3d centre = cam.Center();
  const float offset = 0.5f * (ss - 1);
  for (int i = 0; i < model.StrandCount(); ++i) {
    for (int k = model.offsets[i]; k < model.offsets[i + 1]; ++k) {
      const Eigen::Vector3d& p = pf.frame.points[k];
      const Eigen::Vector3d pc = cam.CamFromWorld(p);
      ProjectedVertex& v = proj[k];
      v.valid = pc.z() > kNearPlane_m;
      if (!v.valid) continue;
      const Eigen::Vector2d px = cam.ProjectCam(pc);
      v.x = static_cast<float>(px.x()) * ss + offset;
      v.y = static_cast<float>(px.y()) * ss + offset;
      v.z = static_cast<float>(pc.z());
      const Eigen::Vector3f view_dir = (centre - p).normalized().cast<float>();
      color[k] = ShadeStrandPoint(model, pf, options, i, k, view_dir);
    }
  }
  const float base_hw = static_cast<float>(0.5 * options.strand_width_px * ss);
  for (int i = 0; i < model.StrandCount(); ++i) {
    const int begin = model.offsets[i];
    const int count = model.StrandSize(i);
    const float hw_root = base_hw * model.strand_width_scale[i];
    for (int j = 0; j + 1 < count; ++j) {
      const ProjectedVertex& a = proj[begin + j];
      const ProjectedVertex& b = proj[begin + j + 1];
      if (!a.valid || !b.valid) continue;
      const float u = (j + 0.5f) / (count - 1);
      const float hw = std::max(kMinHalfWidthSubsamples, hw_root * (1.0f - kTipTaper * u));
      DrawSegment(a, b, color[begin + j], color[begin + j + 1], hw, i + 1, buf);
    }
  }
}

void RenderSubsamples(const Camera& cam, const HairModel& model, const PreparedFrame& pf,
                      const RenderOptions& options, Subsamples* buf) {
  const int ss = options.supersampling;
  buf->Reset(cam.width * ss, cam.height * ss);
  RasterizeHead(cam, model, pf, options, ss, buf);
  RasterizeHair(cam, model, pf, options, ss, buf);
}

std::vector<Eigen::Vector3f> BackgroundImage(const Camera& cam) {
  std::vector<Eigen::Vector3f> bg(static_cast<size_t>(cam.width) * cam.height);
  const Eigen::Matrix3d r_t = cam.R.transpose();
  for (int y = 0; y < cam.height; ++y) {
    for (int x = 0; x < cam.width; ++x) {
      const Eigen::Vector2d n = cam.Normalize({static_cast<double>(x), static_cast<double>(y)});
      const Eigen::Vector3d d = (r_t * Eigen::Vector3d(n.x(), n.y(), 1.0)).normalized();
      bg[static_cast<size_t>(y) * cam.width + x] = Background(d.cast<float>());
    }
  }
  return bg;
}

}  // namespace

std::vector<Light> DefaultLights() {
  std::vector<Light> lights(3);
  lights[0].direction = Eigen::Vector3d(0.45, 0.75, 0.55).normalized();
  lights[0].color = Eigen::Vector3f(1.0f, 0.96f, 0.9f) * 2.4f;
  lights[1].direction = Eigen::Vector3d(-0.8, 0.15, 0.45).normalized();
  lights[1].color = Eigen::Vector3f(0.55f, 0.62f, 0.75f) * 1.1f;
  lights[2].direction = Eigen::Vector3d(0.15, 0.55, -0.8).normalized();
  lights[2].color = Eigen::Vector3f(1.0f, 0.95f, 0.9f) * 1.6f;
  return lights;
}

void RenderOptions::Validate() const {
  auto fail = [](const std::string& field, const std::string& value, const std::string& rule) {
    throw OptionsError("RenderOptions." + field, value + " " + rule);
  };
  if (supersampling < 1 || supersampling > 7 || supersampling % 2 == 0)
    fail("supersampling", Str(supersampling), "is not odd in [1, 7]");
  if (!(strand_width_px >= 0.1 && strand_width_px <= 3.0))
    fail("strand_width_px", Str(strand_width_px), "is outside [0.1, 3] px");
  if (!(noise_sigma >= 0 && noise_sigma <= 50))
    fail("noise_sigma", Str(noise_sigma), "is outside [0, 50] grey levels");
  if (!(noise_grain_px >= 0 && noise_grain_px <= 8))
    fail("noise_grain_px", Str(noise_grain_px), "is outside [0, 8] px");
  if (!(ambient >= 0 && ambient <= 2)) fail("ambient", Str(ambient), "is outside [0, 2]");
  if (!(shadow_extinction_width_m >= 0 && shadow_extinction_width_m <= 0.01))
    fail("shadow_extinction_width_m", Str(shadow_extinction_width_m), "is outside [0, 0.01] m");
  if (!(shadow_voxel_m >= 0.002 && shadow_voxel_m <= 0.05))
    fail("shadow_voxel_m", Str(shadow_voxel_m), "is outside [0.002, 0.05] m");
  if (lights.empty() || lights.size() > 4)
    fail("lights", Str(lights.size()), "lights; 1 to 4 are allowed");
  for (const Light& l : lights) {
    if (std::fabs(l.direction.norm() - 1.0) > 1e-6)
      fail("lights.direction", Str(l.direction.norm()), "(norm) is not 1");
    if (!l.color.allFinite() || l.color.minCoeff() < 0)
      fail("lights.color", Str(l.color.minCoeff()), "is negative or not finite");
  }
  if (threads < 0) fail("threads", Str(threads), "is negative");
}

PreparedFrame PrepareFrame(const HairModel& model, HairFrame frame, const RenderOptions& options) {
  options.Validate();
  PreparedFrame pf;
  pf.frame = std::move(frame);
  const std::vector<Eigen::Vector3d>& pts = pf.frame.points;
  HairShading& sh = pf.shading;
  const int n = model.PointCount();
  const int lights = static_cast<int>(options.lights.size());
  const Eigen::Isometry3d head_from_world = pf.frame.world_from_head.inverse();

  // Tangents and normal proxies: outward from the head centre above it,
  // horizontally outward from the vertical axis below it.
  sh.tangent.resize(n);
  sh.normal.resize(n);
  for (int i = 0; i < model.StrandCount(); ++i) {
    const int b = model.offsets[i], e = model.offsets[i + 1];
    for (int k = b; k < e; ++k) {
      const Eigen::Vector3d t =
          (pts[std::min(k + 1, e - 1)] - pts[std::max(k - 1, b)]).normalized();
      const Eigen::Vector3d ph = head_from_world * pts[k];
      Eigen::Vector3d nh = ph - Eigen::Vector3d(0.0, std::min(0.0, ph.y()), 0.0);
      Eigen::Vector3d nw = pf.frame.world_from_head.linear() * nh;
      nw -= nw.dot(t) * t;
      if (nw.norm() < 1e-9) nw = t.unitOrthogonal();
      sh.tangent[k] = t.cast<float>();
      sh.normal[k] = nw.normalized().cast<float>();
    }
  }

  // Density grid over the hair and the head.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e30), hi = Eigen::Vector3d::Constant(-1e30);
  for (const Eigen::Vector3d& p : pts) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double head_r = model.head.semi_axes_m.maxCoeff();
  lo = lo.cwiseMin(pf.frame.world_from_head.translation() - Eigen::Vector3d::Constant(head_r));
  hi = hi.cwiseMax(pf.frame.world_from_head.translation() + Eigen::Vector3d::Constant(head_r));
  const double voxel = options.shadow_voxel_m;
  lo -= Eigen::Vector3d::Constant(2 * voxel);
  hi += Eigen::Vector3d::Constant(2 * voxel);
  Grid g;
  g.origin = lo.cast<float>();
  g.voxel = static_cast<float>(voxel);
  for (int a = 0; a < 3; ++a)
    g.size[a] = std::clamp(static_cast<int>(std::ceil((hi[a] - lo[a]) / voxel)), 2, 256);
  std::vector<float> density(g.Count(), 0.0f);
  const float inv_volume = 1.0f / (g.voxel * g.voxel * g.voxel);
  for (int i = 0; i < model.StrandCount(); ++i) {
    for (int k = model.offsets[i]; k + 1 < model.offsets[i + 1]; ++k) {
      const Eigen::Vector3f mid = (0.5 * (pts[k] + pts[k + 1])).cast<float>();
      const float len = static_cast<float>((pts[k + 1] - pts[k]).norm());
      const Eigen::Vector3f q = (mid - g.origin) / g.voxel - Eigen::Vector3f::Constant(0.5f);
      int i0[3];
      float f[3];
      for (int a = 0; a < 3; ++a) {
        const float c = std::clamp(q[a], 0.0f, static_cast<float>(g.size[a] - 1) - 1e-3f);
        i0[a] = static_cast<int>(c);
        f[a] = c - i0[a];
      }
      for (int c = 0; c < 8; ++c) {
        const int dx = c & 1, dy = (c >> 1) & 1, dz = (c >> 2) & 1;
        const float w = (dx ? f[0] : 1 - f[0]) * (dy ? f[1] : 1 - f[1]) * (dz ? f[2] : 1 - f[2]);
        density[g.Index(std::min(i0[0] + dx, g.size.x() - 1), std::min(i0[1] + dy, g.size.y() - 1),
                        std::min(i0[2] + dz, g.size.z() - 1))] += w * len * inv_volume;
      }
    }
  }

  // Transmittance toward each light: march through the density grid.
  const float extinction = static_cast<float>(options.shadow_extinction_width_m);
  sh.grid_origin = g.origin;
  sh.voxel_m = g.voxel;
  sh.grid_size = g.size;
  sh.light_transmittance.assign(lights, std::vector<float>(g.Count(), 1.0f));
  // Each item writes only its own voxels, so the result does not depend on the split.
  ParallelForEach(0, lights * g.size.z(), ThreadCount(options), Split::kBlocks, [&](int item) {
    const int l = item / g.size.z();
    const int z = item % g.size.z();
    const Eigen::Vector3f dir = options.lights[l].direction.cast<float>();
    std::vector<float>& trans = sh.light_transmittance[l];
    for (int y = 0; y < g.size.y(); ++y) {
      for (int x = 0; x < g.size.x(); ++x) {
        Eigen::Vector3f q(x + 0.5f, y + 0.5f, z + 0.5f);
        q += 0.5f * dir;  // half a voxel: skip most of the own voxel
        float depth = 0.0f;
        while (true) {
          const int xi = static_cast<int>(std::floor(q.x()));
          const int yi = static_cast<int>(std::floor(q.y()));
          const int zi = static_cast<int>(std::floor(q.z()));
          if (xi < 0 || yi < 0 || zi < 0 || xi >= g.size.x() || yi >= g.size.y() ||
              zi >= g.size.z())
            break;
          depth += density[g.Index(xi, yi, zi)];
          q += dir;
        }
        trans[g.Index(x, y, z)] = std::exp(-extinction * depth * g.voxel);
      }
    }
  });

  // Local density blurred over 3x3x3 voxels, for ambient occlusion.
  std::vector<float> blurred(g.Count(), 0.0f);
  for (int z = 0; z < g.size.z(); ++z) {
    for (int y = 0; y < g.size.y(); ++y) {
      for (int x = 0; x < g.size.x(); ++x) {
        float sum = 0.0f;
        int count = 0;
        for (int dz = -1; dz <= 1; ++dz) {
          for (int dy = -1; dy <= 1; ++dy) {
            for (int dx = -1; dx <= 1; ++dx) {
              const int xi = x + dx, yi = y + dy, zi = z + dz;
              if (xi < 0 || yi < 0 || zi < 0 || xi >= g.size.x() || yi >= g.size.y() ||
                  zi >= g.size.z())
                continue;
              sum += density[g.Index(xi, yi, zi)];
              ++count;
            }
          }
        }
        blurred[g.Index(x, y, z)] = sum / count;
      }
    }
  }

  // Per point: light visibility (grid transmittance times head shadow) and AO.
  sh.light_visibility.assign(static_cast<size_t>(n) * lights, 1.0f);
  sh.ambient_occlusion.assign(n, 1.0f);
  ParallelForEach(0, model.StrandCount(), ThreadCount(options), Split::kBlocks, [&](int i) {
    const int b = model.offsets[i], e = model.offsets[i + 1];
    for (int k = b; k < e; ++k) {
      const Eigen::Vector3f p = pts[k].cast<float>();
      const Eigen::Vector3d ph = head_from_world * pts[k];
      for (int l = 0; l < lights; ++l) {
        float vis = SampleTrilinear(g, sh.light_transmittance[l], p);
        const Eigen::Vector3d dir_h = head_from_world.linear() * options.lights[l].direction;
        if (model.head.Intersect(ph, dir_h, 1e-4)) vis *= kHeadShadowTransmittance;
        sh.light_visibility[static_cast<size_t>(k) * lights + l] = vis;
      }
      const float u = static_cast<float>(k - b) / std::max(1, e - b - 1);
      const float local = SampleTrilinear(g, blurred, p);
      sh.ambient_occlusion[k] = std::exp(-kAmbientOcclusionScale * extinction * local * 0.02f) *
                                (0.45f + 0.55f * SmoothStep(0.0f, 0.3f, u));
    }
  });
  return pf;
}

RenderedView RenderHairView(const Camera& cam, const HairModel& model,
                            const std::vector<const PreparedFrame*>& subframes,
                            const RenderOptions& options, uint32_t noise_seed) {
  options.Validate();
  if (subframes.empty()) throw OptionsError("subframes", "no frame to render");
  const int ss = options.supersampling;
  const int w = cam.width, h = cam.height;
  const int s2 = ss * ss;
  const int centre = (ss / 2) * ss + ss / 2;
  const int mid = static_cast<int>(subframes.size()) / 2;
  const int mask_min = static_cast<int>(std::ceil(kMaskMinHairShare * s2 - 1e-9));
  const std::vector<Eigen::Vector3f> bg = BackgroundImage(cam);
  std::vector<Eigen::Vector3f> accum(static_cast<size_t>(w) * h, Eigen::Vector3f::Zero());
  RenderedView out;
  Subsamples buf;
  for (int f = 0; f < static_cast<int>(subframes.size()); ++f) {
    RenderSubsamples(cam, model, *subframes[f], options, &buf);
    const bool truth = f == mid;
    if (truth) {
      out.mask = cv::Mat(h, w, CV_8U, cv::Scalar(0));
      out.depth_m = cv::Mat(h, w, CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
      out.strand_id = cv::Mat(h, w, CV_32S, cv::Scalar(0));
      out.hair = cv::Mat(h, w, CV_32F, cv::Scalar(0));
      out.orientation_re = cv::Mat(h, w, CV_32F, cv::Scalar(0));
      out.orientation_im = cv::Mat(h, w, CV_32F, cv::Scalar(0));
      out.confidence = cv::Mat(h, w, CV_32F, cv::Scalar(0));
    }
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const Eigen::Vector3f& background = bg[static_cast<size_t>(y) * w + x];
        Eigen::Vector3f sum = Eigen::Vector3f::Zero();
        int hair_count = 0;
        size_t centre_idx = 0;
        for (int j = 0; j < ss; ++j) {
          const size_t row = static_cast<size_t>(y * ss + j) * buf.width + x * ss;
          for (int i = 0; i < ss; ++i) {
            const size_t idx = row + i;
            const int id = buf.id[idx];
            sum += id != 0 ? buf.color[idx] : background;
            if (id > 0) ++hair_count;
            if (j * ss + i == centre) centre_idx = idx;
          }
        }
        accum[static_cast<size_t>(y) * w + x] += sum / static_cast<float>(s2);
        if (!truth) continue;
        const int id = buf.id[centre_idx];
        if (id != 0) out.depth_m.at<float>(y, x) = buf.z[centre_idx];
        if (id > 0) {
          out.strand_id.at<int>(y, x) = id;
          out.hair.at<float>(y, x) = 1.0f;
          const float th = buf.theta[centre_idx];
          out.orientation_re.at<float>(y, x) = std::cos(2 * th);
          out.orientation_im.at<float>(y, x) = std::sin(2 * th);
          out.confidence.at<float>(y, x) = 1.0f;
        }
        if (id > 0 || hair_count >= mask_min) out.mask.at<uchar>(y, x) = 255;
      }
    }
  }
  const float inv = 1.0f / static_cast<float>(subframes.size());
  for (Eigen::Vector3f& c : accum) c *= inv;
  out.color = EncodeColor(accum, w, h, options, noise_seed);
  return out;
}

std::vector<RenderedView> RenderHairViews(const Rig& rig, const HairModel& model,
                                          const std::vector<const PreparedFrame*>& subframes,
                                          const RenderOptions& options, uint32_t seed, int frame) {
  options.Validate();
  const int cams = static_cast<int>(rig.cameras.size());
  std::vector<RenderedView> views(cams);
  ParallelForEach(0, cams, ThreadCount(options), Split::kInterleaved, [&](int c) {
    const uint32_t noise_seed =
        MixSeed(seed, static_cast<uint32_t>(c), static_cast<uint32_t>(frame));
    views[c] = RenderHairView(rig.cameras[c], model, subframes, options, noise_seed);
  });
  return views;
}

cv::Mat RenderBackgroundPlate(const Camera& cam, const RenderOptions& options,
                              uint32_t noise_seed) {
  options.Validate();
  return EncodeColor(BackgroundImage(cam), cam.width, cam.height, options, noise_seed);
}

cv::Mat RenderBoardView(const Camera& cam, const Checkerboard& board,
                        const std::vector<Eigen::Isometry3d>& world_from_board,
                        const RenderOptions& options, uint32_t noise_seed) {
  options.Validate();
  if (world_from_board.empty()) throw OptionsError("world_from_board", "no pose to render");
  const int ss = options.supersampling;
  const int w = cam.width, h = cam.height;
  const std::vector<Eigen::Vector3f> bg = BackgroundImage(cam);
  std::vector<Eigen::Vector3f> accum(static_cast<size_t>(w) * h, Eigen::Vector3f::Zero());
  const Eigen::Matrix3d r_t = cam.R.transpose();
  const RayMaker rays{cam, ss, r_t, cam.HasDistortion()};
  const double sq = board.square_m;
  const double x_lo = -2 * sq, x_hi = (board.inner_cols + 1) * sq;
  const double y_lo = -2 * sq, y_hi = (board.inner_rows + 1) * sq;
  const Light& key = options.lights.front();
  for (const Eigen::Isometry3d& pose : world_from_board) {
    const Eigen::Isometry3d board_from_world = pose.inverse();
    const Eigen::Vector3d o = board_from_world * cam.Center();
    const Eigen::Vector3d normal_world = pose.linear() * Eigen::Vector3d(0, 0, -1);
    const float lambert = static_cast<float>(std::fabs(normal_world.dot(key.direction)));
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        Eigen::Vector3f sum = Eigen::Vector3f::Zero();
        for (int j = 0; j < ss; ++j) {
          for (int i = 0; i < ss; ++i) {
            const Eigen::Vector3d d =
                board_from_world.linear() * (r_t * rays.Dir(x * ss + i, y * ss + j));
            Eigen::Vector3f c = bg[static_cast<size_t>(y) * w + x];
            if (std::fabs(d.z()) > 1e-12) {
              const double s = -o.z() / d.z();
              const Eigen::Vector3d p = o + s * d;
              if (s > 0 && p.x() >= x_lo && p.x() <= x_hi && p.y() >= y_lo && p.y() <= y_hi) {
                const int cx = static_cast<int>(std::floor(p.x() / sq));
                const int cy = static_cast<int>(std::floor(p.y() / sq));
                const bool inside =
                    cx >= -1 && cx < board.inner_cols && cy >= -1 && cy < board.inner_rows;
                const bool black = inside && ((cx + cy) % 2 == 0);
                const float albedo = black ? 0.03f : 0.75f;
                c = Eigen::Vector3f::Constant(albedo * (0.25f + 0.55f * lambert));
              }
            }
            sum += c;
          }
        }
        accum[static_cast<size_t>(y) * w + x] += sum / static_cast<float>(ss * ss);
      }
    }
  }
  const float inv = 1.0f / static_cast<float>(world_from_board.size());
  for (Eigen::Vector3f& c : accum) c *= inv;
  return EncodeColor(accum, w, h, options, noise_seed);
}

}  // namespace hair4d::synth
