// Renderer of the synthetic captures: colour images and pixel-centre ground
// truth for every camera.
//
// Method. Each view is rasterised at `supersampling` x `supersampling`
// subsamples per pixel with a z-buffer; the centre subsample of each block is
// exactly the pixel centre (pixel (0,0) is the centre of the top-left pixel), so
// depth, strand id and orientation ground truth are point samples at pixel
// centres, while colour and mask are box-filtered over the block. The head is
// ray-cast analytically (ray-ellipsoid); strands are thin capsules between
// consecutive points (strand_width_px wide at the output resolution, tapered
// toward the tip). Strand shading is Kajiya-Kay (Kajiya & Kay, SIGGRAPH 1989)
// with the two shifted highlights of Marschner et al. (SIGGRAPH 2003) as in
// Scheuermann's real-time hair: a whitish primary highlight shifted toward the
// root and a hair-coloured secondary one shifted toward the tip; both depend on
// the view direction, so colours differ between views while orientations agree.
// Self-shadowing is a deep-opacity approximation: strand density splatted in a
// voxel grid and integrated toward each light (Lokovic & Veach 2000 in spirit),
// plus head shadows and ambient occlusion from the local density and near the
// roots. Background: vertical gradient plus low-frequency texture in the world
// viewing direction. Colours are computed linearly and stored gamma-encoded
// (2.2). Compute only: no I/O.
//
// Conventions: depth is z along the optical axis in metres; orientation theta in
// [0, pi) from image x toward +y (down); strand ids are 0-based in the model and
// stored +1 in strand_id (0 = no strand).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "core/geometry/camera.h"
#include "core/geometry/rig.h"
#include "data/synth/hair_model.h"
#include "data/synth/motion.h"
#include "data/synth/rig_presets.h"

namespace hair4d::synth {

struct Light {
  Eigen::Vector3d direction{0, 1, 0};  // unit, world frame, toward the light
  Eigen::Vector3f color{1, 1, 1};      // linear RGB radiance scale
};

// Key light front-right-above, cool fill from the left, rim light behind-above.
std::vector<Light> DefaultLights();

// A pixel is hair in the mask when its centre subsample sees a strand or when at
// least kMaskMinHairShare of its subsamples do (nearest surface is a strand).
constexpr double kMaskMinHairShare = 1.0 / 3.0;

struct RenderOptions {
  int supersampling = 3;         // odd, [1, 7]; subsamples per pixel per axis
  double strand_width_px = 0.6;  // nominal strand width at the output resolution, [0.1, 3]
  double noise_sigma = 0.0;      // Gaussian sensor noise, grey levels (0-255), [0, 50]
  double noise_grain_px = 0.0;   // noise correlation length (Gaussian sigma), px, [0, 8]; 0 white
  double ambient = 0.35;         // ambient light level, [0, 2]
  double shadow_extinction_width_m = 2.0e-4;    // effective strand width for shadows, [0, 0.01] m
  double shadow_voxel_m = 0.006;                // voxel size of the shadow grid, [0.002, 0.05] m
  std::vector<Light> lights = DefaultLights();  // 1-4 lights
  int threads = 0;  // worker threads (cameras, shadow grid), 0 = hardware; any value
                    // gives identical images

  void Validate() const;  // OptionsError naming the field
};

// View-independent shading of one frame (computed once, shared by all views).
struct HairShading {
  std::vector<Eigen::Vector3f> tangent;  // per point, unit, world
  std::vector<Eigen::Vector3f> normal;   // per point, unit, orthogonal to tangent
  std::vector<float> light_visibility;   // per point x light, in [0, 1]
  std::vector<float> ambient_occlusion;  // per point, in [0, 1]
  // Shadow grid: transmittance toward each light, for the skin.
  Eigen::Vector3f grid_origin = Eigen::Vector3f::Zero();
  float voxel_m = 0.01f;
  Eigen::Vector3i grid_size = Eigen::Vector3i::Zero();
  std::vector<std::vector<float>> light_transmittance;  // per light, per voxel
};

struct PreparedFrame {
  HairFrame frame;
  HairShading shading;
};

// Computes the view-independent shading for `frame`.
PreparedFrame PrepareFrame(const HairModel& model, HairFrame frame, const RenderOptions& options);

struct RenderedView {
  cv::Mat color;           // CV_8UC3, BGR
  cv::Mat mask;            // CV_8U, 255 = hair (rule: kMaskMinHairShare), 0 otherwise
  cv::Mat depth_m;         // CV_32F, z of the nearest surface (hair or head) at the pixel
                           // centre, NaN = background
  cv::Mat strand_id;       // CV_32S, strand id + 1 at the pixel centre, 0 = none
  cv::Mat hair;            // CV_32F, 1 where the pixel-centre surface is a strand
  cv::Mat orientation_re;  // CV_32F, cos 2 theta of the projected tangent (0 off hair)
  cv::Mat orientation_im;  // CV_32F, sin 2 theta
  cv::Mat confidence;      // CV_32F, 1 at hair pixels, 0 elsewhere
};

// Renders one view. `subframes` are averaged for the colour (motion blur; one
// entry = no blur); the ground truth comes from the middle entry.
// `noise_seed` seeds the sensor noise.
RenderedView RenderHairView(const Camera& camera, const HairModel& model,
                            const std::vector<const PreparedFrame*>& subframes,
                            const RenderOptions& options, uint32_t noise_seed);

// All cameras of `rig`, rendered on options.threads threads; the noise seed of
// camera c is MixSeed(seed, c, frame).
std::vector<RenderedView> RenderHairViews(const Rig& rig, const HairModel& model,
                                          const std::vector<const PreparedFrame*>& subframes,
                                          const RenderOptions& options, uint32_t seed, int frame);

// Background plate of `camera`: the scene without head and hair (what a lab
// films with the empty rig before the subject sits down), exactly the backdrop
// that RenderHairView composites behind the subject, with sensor noise from
// `noise_seed`. CV_8UC3 BGR.
cv::Mat RenderBackgroundPlate(const Camera& camera, const RenderOptions& options,
                              uint32_t noise_seed);

// Checkerboard scene: the board (world_from_board per subframe, averaged for
// motion blur) in front of the background, lit by the key light. CV_8UC3 BGR.
cv::Mat RenderBoardView(const Camera& camera, const Checkerboard& board,
                        const std::vector<Eigen::Isometry3d>& world_from_board,
                        const RenderOptions& options, uint32_t noise_seed);

}  // namespace hair4d::synth
