// Discrete depth-label MRF of one reference view (ALGORITHM.md §5):
//
//   E(D) = Σ_p C(p, k_p) + λ Σ_{(p,q)∈N4} w_pq · min(|k_p − k_q|, τ)
//
// minimised by alpha-expansion (Boykov, Veksler, Zabih, "Fast Approximate Energy
// Minimization via Graph Cuts", PAMI 2001). Each binary expansion move is built as
// in Kolmogorov and Zabih, "What Energy Functions Can Be Minimized via Graph Cuts?"
// (PAMI 2004) and solved by max-flow with OpenCV's cv::detail::GCGraph (the
// Boykov-Kolmogorov algorithm). The truncated linear term is a metric, so every
// move is regular and the result is within a factor 2·τ of the optimum.
//
// Conventions: labels index a CostVolume (0 .. num_labels-1, inverse-depth planes
// of DepthLabels); label maps are CV_32S, height × width, pixel (x, y) at row y.
// Pixels outside the validity mask are not in the MRF: they carry no data term,
// no edges, and their label is passed through unchanged. Edge weights are given
// per pixel for the edge to its right neighbour (x+1, y) and to its lower
// neighbour (x, y+1); the last column / row of those maps is ignored.
// Compute functions only: no I/O.
#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "core/stereo/cost_volume.h"
#include "core/stereo/label_band.h"

namespace hair4d {

// Label of a pixel that is outside the validity mask and had no initial label.
inline constexpr int kInvalidLabel = -1;

struct MrfOptions {
  // Smoothness weight λ, cost units per label step; >= 0; docs/DEFAULTS.md.
  double lambda = 0.15;
  // Truncation τ of the linear smoothness term, labels; >= 1.
  int truncation_labels = 4;
  // Maximum number of sweeps over all labels; >= 1.
  int max_sweeps = 5;
  // Stop when a sweep lowers the energy by less than this fraction of it; in [0, 1).
  double relative_tolerance = 1e-3;
  // Label skipping (approximate speed-up): label α is offered to pixel p only when
  // C(p, α) <= min_k C(p, k) + label_skip_margin, or α is within one label of a
  // valid 4-neighbour's current label (so outliers can still join their
  // neighbours). Cost units, > 0. nullopt: every label in the band is offered and
  // each move is solved exactly (about 6× slower at 640×480×96, mrf_bench).
  std::optional<double> label_skip_margin = 0.5;

  // Throws OptionsError naming the field, its value and the rule.
  void Validate() const;
};

// Smoothness weights w_pq in [0, 1] (CV_32F, height × width): `right` for the edge
// (x, y)–(x+1, y), `down` for (x, y)–(x, y+1). Empty maps mean w = 1 everywhere.
struct EdgeWeights {
  cv::Mat right;
  cv::Mat down;
};

// Everything per pixel that the energy needs besides the cost volume.
struct MrfTerms {
  cv::Mat valid_mask;  // CV_8U, non-zero = in the MRF; empty = every pixel
  EdgeWeights weights;
  LabelBand band;  // e.g. the temporal prediction k̂ ± Δ; the initial labelling is clamped
                   // into it, and each move only visits the pixels whose band holds α
  cv::Mat initial_labels;  // CV_32S warm start; empty = winner-take-all
};

struct MrfSummary {
  double initial_energy = 0.0;
  double final_energy = 0.0;
  int sweeps = 0;                      // sweeps run (each visits every label once)
  std::vector<double> sweep_energies;  // energy after each sweep
  int moves_solved = 0;                // expansion moves that ran a max-flow
  int moves_accepted = 0;              // moves that lowered the energy
  double seconds = 0.0;                // wall time of SolveMrf
};

struct MrfResult {
  cv::Mat labels;  // CV_32S
  MrfSummary summary;
};

// Orientation-weighted smoothness, w_pq = exp(−|O(p) − O(q)|² / 2σ_w²), from the
// doubled-angle orientation field O = re + i·im (CV_32F maps). σ_w > 0 (|O| ≤ 1,
// so σ_w is in orientation-field units; ALGORITHM.md default 0.35).
EdgeWeights OrientationEdgeWeights(const cv::Mat& re, const cv::Mat& im, double sigma_w);

// Per pixel, the label of least cost within the band (first one on ties);
// kInvalidLabel outside the mask.
cv::Mat WinnerTakeAll(const CostVolume& cost, const cv::Mat& valid_mask = cv::Mat(),
                      const LabelBand& band = LabelBand());

// E(D) of a labelling (valid pixels only; edges between two valid pixels only).
// Labels of valid pixels must lie in [0, num_labels).
double MrfEnergy(const MrfOptions& options, const CostVolume& cost, const MrfTerms& terms,
                 const cv::Mat& labels);

// Alpha-expansion. Throws OptionsError for bad options and MismatchError when a
// map's size or type does not fit the cost volume. The energy never increases
// from the initial labelling (winner-take-all when none is given).
MrfResult SolveMrf(const MrfOptions& options, const CostVolume& cost, const MrfTerms& terms);

}  // namespace hair4d
