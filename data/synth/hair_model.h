// The synthetic hairstyle at rest: strands rooted on the scalp of the head
// ellipsoid, grown along the head and down the back, shaped by a preset
// (straight, wavy, curly) and gathered into clumps (each clump has a guide
// strand; followers are pulled toward the guide, more toward the tips).
//
// Everything is in the head frame (data/synth/head.h), metres. Strand i owns
// points [offsets[i], offsets[i+1]); point 0 is the root. The model is fixed for
// a capture: point j of strand i is the same material point in every frame.
// Generation is deterministic for a given HairOptions (one std::mt19937).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "data/synth/head.h"

namespace hair4d::synth {

enum class HairPreset { kStraight, kWavy, kCurly };

// "straight", "wavy", "curly".
std::string HairPresetName(HairPreset preset);

struct HairOptions {
  HairPreset preset = HairPreset::kWavy;
  // Number of strands, [100, 30000]; 5,000-30,000 for realistic captures,
  // fewer for fast tests.
  int strand_count = 10000;
  // Points per strand (root included), [8, 64]; 0 = preset default (32; 40 for curly).
  int points_per_strand = 0;
  // Strand length range in metres, 0.05 <= min <= max <= 0.5; 0 = preset default
  // (straight/wavy 0.15-0.27 m, curly 0.15-0.22 m).
  double min_length_m = 0.0;
  double max_length_m = 0.0;
  // Average strands per clump, [1, 500].
  double strands_per_clump = 30.0;
  // How strongly followers are pulled to their guide at the tip, [0, 1].
  double clump_strength = 0.75;
  // Largest height of a strand above the scalp, metres, [0.002, 0.03]: the hair
  // layer is between ~1 mm and this thick over the scalp.
  double layer_thickness_m = 0.012;
  uint32_t seed = 1;

  // Throws OptionsError naming the field, the value and the rule.
  void Validate() const;
  // Points per strand after applying the preset default.
  int PointsPerStrand() const;
  double MinLength() const;
  double MaxLength() const;
};

struct HairModel {
  Ellipsoid head;
  std::vector<int> offsets;                    // strand_count + 1 entries
  std::vector<Eigen::Vector3d> rest_points;    // head frame, metres
  std::vector<int> clump_of_strand;            // clump index per strand
  std::vector<int> guide_of_clump;             // guide strand per clump
  std::vector<Eigen::Vector3f> strand_albedo;  // linear RGB in [0,1]
  std::vector<float> strand_width_scale;       // multiplies the drawn width, ~[0.55, 1.45]
  std::vector<float> strand_stiffness_scale;   // multiplies the dynamics stiffness, ~[0.6, 1.6]

  int StrandCount() const { return static_cast<int>(offsets.size()) - 1; }
  int PointCount() const { return static_cast<int>(rest_points.size()); }
  int StrandSize(int strand) const { return offsets[strand + 1] - offsets[strand]; }
};

// Grows the hairstyle. Compute only (no I/O). Validates `options`.
HairModel GenerateHair(const HairOptions& options, const Ellipsoid& head = Ellipsoid());

// True where the unit-sphere direction `u` (head frame, u = p / semi_axes
// normalised) lies inside the scalp region (top, sides above the ears, back
// down to the nape; the forehead and face stay bare).
bool OnScalp(const Eigen::Vector3d& u);

}  // namespace hair4d::synth
