// Hair masks from a clean background plate (issue 5): what a lab films with the
// empty rig before the subject sits down. Pixels are images of the same size,
// CV_8UC3 BGR, gamma-encoded grey levels 0-255; masks are CV_8U, 255 = hair.
//
// Method, per pixel, in three steps:
//  1. Foreground (head + hair): both images blurred by a Gaussian of
//     `blur_sigma_px`; foreground where the largest per-channel difference
//     |image - plate| >= `difference_threshold` (background subtraction against a
//     static plate, the static-camera case of Ross, "Evaluation and Improvement of
//     Region-based Motion Segmentation", VMV 2003).
//  2. Skin key: background difference cannot tell hair from face. A foreground
//     pixel is skin when it is smooth AND skin-coloured:
//       texture = sqrt(box mean over (2 texture_radius_px + 1)^2 of |∇ grey|^2)
//                 < skin_max_texture        (hair is a dense field of thin
//                                             strands: strong gradients; skin is
//                                             smoothly shaded)
//       chromaticity r = R/(R+G+B), g = G/(R+G+B) within skin_max_chroma_distance
//                 of (skin_r, skin_g)       (a colour key on skin)
//       value max(R,G,B) >= skin_min_value  (dark hair in shadow is not skin)
//     The key then grows by `skin_grow_px` into smooth foreground (the
//     silhouette, where colours mix with the backdrop). Texture counts only
//     gradients inside the foreground, so the silhouette edge is no texture.
//     hair = foreground AND NOT skin.
//  3. Morphology: closing with a disc of `close_radius_px` (joins strands), an
//     opening with a disc of `open_radius_px` (drops specks; 0 = none), connected
//     regions smaller than `min_component_pixels` removed, holes (not-hair regions
//     that do not touch the border) smaller than `max_hole_pixels` filled.
//
// Compute only: no I/O. Errors: MismatchError for sizes or types that differ,
// OptionsError from Validate().
#pragma once

#include <opencv2/core.hpp>

namespace hair4d {

struct PlateMaskOptions {
  double blur_sigma_px = 1.0;  // Gaussian pre-blur of image and plate, pixels; [0, 10], 0 = none
  double difference_threshold =
      10.0;              // max channel |image - plate|, grey levels, that is foreground; (0, 255)
  bool skin_key = true;  // separate skin from hair (step 2); false = head + hair
  int texture_radius_px = 3;      // window radius of the texture measure, pixels; [1, 32]
  double skin_max_texture = 4.0;  // grey levels per pixel: smoother is skin (if skin-coloured); > 0
  double skin_r = 0.395;          // skin chromaticity R/(R+G+B) of the key; (0, 1)
  double skin_g = 0.318;          // skin chromaticity G/(R+G+B) of the key; (0, 1)
  double skin_max_chroma_distance =
      0.06;                        // Euclidean distance in (r, g) that is still skin; (0, 1]
  double skin_min_value = 60.0;    // max(R,G,B) of skin, grey levels; [0, 255]
  int skin_grow_px = 3;            // growth of the skin key into smooth foreground, pixels; [0, 32]
  int close_radius_px = 2;         // closing disc radius, pixels; [0, 32], 0 = none
  int open_radius_px = 1;          // opening disc radius, pixels; [0, 32], 0 = none
  int min_component_pixels = 150;  // drop smaller hair regions, pixels; >= 0
  int max_hole_pixels = 400;       // fill smaller enclosed holes, pixels; >= 0

  // Throws OptionsError naming the field, the value and the rule.
  void Validate() const;
};

struct PlateMaskResult {
  cv::Mat mask;        // CV_8U, 255 = hair (after step 3)
  cv::Mat foreground;  // CV_8U, 255 = background difference (step 1)
  cv::Mat skin;        // CV_8U, 255 = foreground pixels keyed as skin (step 2)
  int hair_pixels = 0;
  int foreground_pixels = 0;
  int skin_pixels = 0;
};

// Hair mask of `image` against the background `plate` (both CV_8UC3, same size).
PlateMaskResult EstimateHairMaskFromPlate(const cv::Mat& image, const cv::Mat& plate,
                                          const PlateMaskOptions& options);

}  // namespace hair4d
