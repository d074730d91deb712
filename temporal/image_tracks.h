// Sparse image tracks of template vertices, lifted to 3D as viewing rays
// (ALGORITHM.md §8.2, "sparse 2D tracks as the initial guess"; issue 4's drift
// control). The depth samples only pin a vertex to the surface: a
// point-to-plane fit lets the template slide along the hair when the hair
// moves sideways, which is most of a head turn. The images see that sideways
// motion, so each vertex that a camera sees at frame t−1 is followed into
// frame t by pyramidal Lucas–Kanade (Bouguet's implementation in OpenCV
// video), and the pixel it lands on becomes a ray from that camera: at t the
// vertex must lie on it. A ray constrains the two directions across it and
// none along it, so one view fixes the sideways motion and the depth samples
// (or a second view) fix the rest; no depth of frame t is needed, so every
// camera of the rig can contribute, not only the reference views.
//
// Chained tracks drift; where the vertex is also seen at an anchor frame (the
// caller's choice, passed as the "key" images and vertices), the chained
// result is refined by tracking from the anchor image (started at the chained
// estimate) and kept when that re-track holds up backwards and agrees with
// the chained one. Finally the rays of one vertex from several views must
// meet (they are triangulated and must reproject within `max_multiview_px`):
// a view whose patch followed another strand or layer loses its ray.
//
// A vertex is tracked in a view only when
//   - it projects inside the image, `margin_px` from the border;
//   - it is the front-most surface there: its depth is within
//     `visibility_tolerance_m` of the template's triangles rasterised into a
//     z-buffer of `zbuffer_cell_px` cells (self-occlusion);
//   - the view's hair mask (when given) marks its pixel as hair at t−1 (so a
//     vertex hidden by skin, which the template does not contain, is not
//     tracked on the skin);
//   - Lucas–Kanade converges and tracking back from t to t−1 lands within
//     `max_forward_backward_px` of the start (Kalal et al., "Forward-Backward
//     Error", ICPR 2010).
// Metres and pixels; compute only: no I/O.
#pragma once

#include <Eigen/Core>
#include <array>
#include <opencv2/core.hpp>
#include <vector>

#include "core/geometry/camera.h"

namespace hair4d {

// Vertex `vertex` should lie on the line origin + s·direction (unit direction).
struct RayConstraint {
  int vertex = 0;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();
};

struct ImageTrackOptions {
  int vertex_stride = 6;                  // track every n-th vertex; [1, 64]
  int window_px = 21;                     // Lucas–Kanade window, odd; [5, 63]
  int pyramid_levels = 3;                 // Lucas–Kanade pyramid levels above the base; [0, 6]
  double max_forward_backward_px = 0.5;   // forward-backward bound; > 0
  double visibility_tolerance_m = 0.004;  // depth slack of the self-occlusion test; > 0
  int zbuffer_cell_px = 2;                // z-buffer cell side; [1, 16]
  int margin_px = 10;                     // keep away from the image border; [0, 100]
  // A re-track from the key (anchor) frame replaces the chained one when they
  // land this close, pixels; > 0.
  double max_key_disagreement_px = 1.5;
  // Rays of one vertex from several views must meet: after triangulating them,
  // each must reproject within this many pixels, or the worst is dropped (both
  // of two); 0 = no check; >= 0.
  double max_multiview_px = 1.0;
  // Window growth with the view's coarse image noise (CoarseImageNoise): pixels of window
  // per grey level above window_noise_floor_grey, up to max_window_px; 0 = fixed; >= 0.
  double window_per_noise_grey = 10.0;
  double window_noise_floor_grey = 2.0;  // coarse noise that keeps window_px, grey levels; >= 0
  int max_window_px = 41;                // odd, [window_px, 63]

  // Throws OptionsError naming the field, its value and the rule.
  void Validate() const;
};

// One view of the rig at frames t−1 and t.
struct TrackView {
  Camera camera;
  cv::Mat previous_grey;  // CV_8U, camera width x height, frame t−1
  cv::Mat grey;           // CV_8U, same size, frame t
  cv::Mat previous_mask;  // CV_8U, 255 = hair; empty = no mask test
  cv::Mat key_grey;       // CV_8U, the key frame's image; empty = chained tracks only
  cv::Mat key_mask;       // CV_8U, the key frame's hair mask; may be empty
};

struct ImageTrackSummary {
  int candidates = 0;    // (vertex, view) pairs tested
  int visible = 0;       // of those, visible at t−1
  int tracked = 0;       // of those, tracked forward and back, and consistent: the rays returned
  int anchored = 0;      // tracks re-tracked from the key frame
  int inconsistent = 0;  // tracks dropped because the views' rays of their vertex do not meet
  double max_noise_grey = 0;  // the largest CoarseImageNoise of the views, grey levels
  int max_window_px = 0;      // the largest Lucas–Kanade window the views used, pixels
};

// The image noise that a Lucas–Kanade window averages out least: the robust standard
// deviation (1.4826·MAD/√2) of the difference of two frames blurred by a Gaussian of 2 px,
// over the pixels that `mask` (CV_8U, 255 = hair; empty = every pixel) does not mark as
// hair. White noise loses most of itself to the blur, noise correlated over a few pixels
// (demosaicing, compression, a denoised render) keeps it. Grey levels; 0 on identical frames.
// Throws MismatchError when the sizes or types differ.
double CoarseImageNoise(const cv::Mat& previous, const cv::Mat& current, const cv::Mat& mask);

// The window for a view of that noise: window_px + window_per_noise_grey · (noise − floor)
// where the noise is above window_noise_floor_grey, rounded to an odd size, at most
// max_window_px.
int TrackWindowPx(const ImageTrackOptions& options, double noise_grey);

// Rays at frame t for the template mesh (`vertices` at t−1, world metres, and
// its `triangles`) in every view. With `key_vertices` (the same vertices at
// the key frame whose images the views carry), each chained track is refined
// by tracking from the key frame, so that errors do not accumulate frame
// after frame. Throws MismatchError naming the view when an image is not CV_8U
// of the camera's size.
std::vector<RayConstraint> TrackVertexRays(
    const std::vector<Eigen::Vector3d>& vertices, const std::vector<std::array<int, 3>>& triangles,
    const std::vector<TrackView>& views, const ImageTrackOptions& options,
    ImageTrackSummary* summary = nullptr,
    const std::vector<Eigen::Vector3d>* key_vertices = nullptr);

}  // namespace hair4d
