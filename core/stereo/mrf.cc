#include "core/stereo/mrf.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <opencv2/imgproc/detail/gcgraph.hpp>
#include <string>

#include "core/util/error.h"
#include "core/util/timer.h"

namespace hair4d {
namespace {

std::string SizeText(const cv::Mat& m) {
  return std::to_string(m.cols) + "x" + std::to_string(m.rows);
}

void CheckMap(const cv::Mat& m, const char* name, int type, const CostVolume& cost) {
  if (m.empty()) return;
  if (m.cols != cost.width() || m.rows != cost.height()) {
    throw MismatchError(name, "size " + SizeText(m) + " differs from the cost volume's " +
                                  std::to_string(cost.width()) + "x" +
                                  std::to_string(cost.height()));
  }
  if (m.type() != type) {
    throw MismatchError(
        name, "type " + std::to_string(m.type()) + " is not the expected " + std::to_string(type));
  }
}

// Band maps as CV_32S, or empty.
cv::Mat BandAs32S(const cv::Mat& m, const char* name, const CostVolume& cost) {
  if (m.empty()) return m;
  if (m.type() != CV_32S && m.type() != CV_16S) {
    throw MismatchError(name, "type " + std::to_string(m.type()) + " is neither CV_32S nor CV_16S");
  }
  CheckMap(m, name, m.type(), cost);
  cv::Mat out;
  m.convertTo(out, CV_32S);
  return out;
}

// The energy's ingredients as flat arrays, shared by MrfEnergy and SolveMrf.
struct Problem {
  int width = 0;
  int height = 0;
  int num_labels = 0;
  int tau = 1;
  std::vector<uint8_t> valid;
  // λ·w_pq for the edge to the right / lower neighbour; 0 when either end is
  // invalid or the neighbour is outside the image.
  std::vector<float> lw_right;
  std::vector<float> lw_down;
  std::vector<int> band_lo;  // empty = full range
  std::vector<int> band_hi;
  const CostVolume* cost = nullptr;

  size_t size() const { return static_cast<size_t>(width) * height; }
  float Cost(int k, size_t p) const { return cost->data()[k * size() + p]; }
  int Truncated(int a, int b) const { return std::min(std::abs(a - b), tau); }
  bool InBand(size_t p, int k) const {
    return band_lo.empty() || (k >= band_lo[p] && k <= band_hi[p]);
  }
};

Problem BuildProblem(const MrfOptions& options, const CostVolume& cost, const MrfTerms& terms) {
  CheckMap(terms.valid_mask, "valid_mask", CV_8U, cost);
  CheckMap(terms.weights.right, "weights.right", CV_32F, cost);
  CheckMap(terms.weights.down, "weights.down", CV_32F, cost);
  CheckMap(terms.initial_labels, "initial_labels", CV_32S, cost);
  if (terms.band.lo.empty() != terms.band.hi.empty()) {
    throw MismatchError("band", "lo and hi must both be given or both be empty");
  }
  Problem pr;
  pr.width = cost.width();
  pr.height = cost.height();
  pr.num_labels = cost.num_labels();
  pr.tau = options.truncation_labels;
  pr.cost = &cost;
  const size_t n = pr.size();
  pr.valid.assign(n, 1);
  if (!terms.valid_mask.empty()) {
    for (int y = 0; y < pr.height; ++y) {
      const uint8_t* row = terms.valid_mask.ptr<uint8_t>(y);
      for (int x = 0; x < pr.width; ++x) {
        pr.valid[static_cast<size_t>(y) * pr.width + x] = row[x] != 0;
      }
    }
  }
  const cv::Mat lo = BandAs32S(terms.band.lo, "band.lo", cost);
  const cv::Mat hi = BandAs32S(terms.band.hi, "band.hi", cost);
  if (!lo.empty()) {
    pr.band_lo.resize(n);
    pr.band_hi.resize(n);
    for (int y = 0; y < pr.height; ++y) {
      for (int x = 0; x < pr.width; ++x) {
        const size_t p = static_cast<size_t>(y) * pr.width + x;
        pr.band_lo[p] = std::max(0, lo.at<int>(y, x));
        pr.band_hi[p] = std::min(pr.num_labels - 1, hi.at<int>(y, x));
        if (pr.valid[p] && pr.band_lo[p] > pr.band_hi[p]) {
          throw MismatchError("band", "empty label range at pixel (" + std::to_string(x) + ", " +
                                          std::to_string(y) + ")");
        }
      }
    }
  }
  const float lambda = static_cast<float>(options.lambda);
  pr.lw_right.assign(n, 0.0f);
  pr.lw_down.assign(n, 0.0f);
  for (int y = 0; y < pr.height; ++y) {
    const float* wr = terms.weights.right.empty() ? nullptr : terms.weights.right.ptr<float>(y);
    const float* wd = terms.weights.down.empty() ? nullptr : terms.weights.down.ptr<float>(y);
    for (int x = 0; x < pr.width; ++x) {
      const size_t p = static_cast<size_t>(y) * pr.width + x;
      if (!pr.valid[p]) continue;
      if (x + 1 < pr.width && pr.valid[p + 1]) pr.lw_right[p] = lambda * (wr ? wr[x] : 1.0f);
      if (y + 1 < pr.height && pr.valid[p + pr.width]) {
        pr.lw_down[p] = lambda * (wd ? wd[x] : 1.0f);
      }
    }
  }
  return pr;
}

double Energy(const Problem& pr, const std::vector<int>& labels) {
  double e = 0.0;
  for (size_t p = 0; p < pr.size(); ++p) {
    if (!pr.valid[p]) continue;
    const int k = labels[p];
    e += pr.Cost(k, p);
    if (pr.lw_right[p] > 0) e += pr.lw_right[p] * pr.Truncated(k, labels[p + 1]);
    if (pr.lw_down[p] > 0) e += pr.lw_down[p] * pr.Truncated(k, labels[p + pr.width]);
  }
  return e;
}

std::vector<int> LabelsFromMat(const Problem& pr, const cv::Mat& m) {
  std::vector<int> labels(pr.size());
  for (int y = 0; y < pr.height; ++y) {
    const int* row = m.ptr<int>(y);
    std::copy(row, row + pr.width, labels.begin() + static_cast<size_t>(y) * pr.width);
  }
  return labels;
}

void CheckLabels(const Problem& pr, const std::vector<int>& labels, const char* name) {
  for (size_t p = 0; p < pr.size(); ++p) {
    if (pr.valid[p] && (labels[p] < 0 || labels[p] >= pr.num_labels)) {
      throw MismatchError(name, "label " + std::to_string(labels[p]) + " at pixel (" +
                                    std::to_string(p % pr.width) + ", " +
                                    std::to_string(p / pr.width) + ") is outside [0, " +
                                    std::to_string(pr.num_labels) + ")");
    }
  }
}

// One alpha-expansion solver; buffers live across moves.
class Expansion {
 public:
  Expansion(const MrfOptions& options, const Problem& pr, std::vector<int> labels)
      : options_(options), pr_(pr), labels_(std::move(labels)) {
    const size_t n = pr_.size();
    cur_cost_.resize(n);
    for (size_t p = 0; p < n; ++p) cur_cost_[p] = pr_.valid[p] ? pr_.Cost(labels_[p], p) : 0.0f;
    node_.assign(n, -1);
    unary_.reserve(n);
    active_.reserve(n);
    // Pixels each label's move visits: every valid pixel, or (with a band) the
    // valid pixels whose band holds the label, in increasing order (a counting
    // sort), so a move does work in proportion to the band, not to the image.
    if (pr_.band_lo.empty()) {
      for (size_t p = 0; p < n; ++p) {
        if (pr_.valid[p]) valid_pixels_.push_back(static_cast<int>(p));
      }
    } else {
      label_start_.assign(pr_.num_labels + 1, 0);
      for (size_t p = 0; p < n; ++p) {
        if (!pr_.valid[p]) continue;
        for (int k = pr_.band_lo[p]; k <= pr_.band_hi[p]; ++k) ++label_start_[k + 1];
      }
      for (int k = 0; k < pr_.num_labels; ++k) label_start_[k + 1] += label_start_[k];
      label_pixels_.resize(label_start_[pr_.num_labels]);
      std::vector<int> fill(label_start_.begin(), label_start_.end() - 1);
      for (size_t p = 0; p < n; ++p) {
        if (!pr_.valid[p]) continue;
        for (int k = pr_.band_lo[p]; k <= pr_.band_hi[p]; ++k)
          label_pixels_[fill[k]++] = static_cast<int>(p);
      }
    }
    if (options_.label_skip_margin) {
      best_cost_.assign(n, std::numeric_limits<float>::infinity());
      if (pr_.band_lo.empty()) {
        for (int k = 0; k < pr_.num_labels; ++k) {
          for (size_t p = 0; p < n; ++p) best_cost_[p] = std::min(best_cost_[p], pr_.Cost(k, p));
        }
      } else {
        for (size_t p = 0; p < n; ++p) {
          if (!pr_.valid[p]) continue;
          for (int k = pr_.band_lo[p]; k <= pr_.band_hi[p]; ++k) {
            best_cost_[p] = std::min(best_cost_[p], pr_.Cost(k, p));
          }
        }
      }
    }
  }

  // Pixels whose band holds alpha (all valid pixels without a band).
  std::pair<const int*, size_t> PixelsOf(int alpha) const {
    if (pr_.band_lo.empty()) return {valid_pixels_.data(), valid_pixels_.size()};
    return {label_pixels_.data() + label_start_[alpha],
            static_cast<size_t>(label_start_[alpha + 1] - label_start_[alpha])};
  }

  const std::vector<int>& labels() const { return labels_; }

  // True when alpha is within one label of a valid 4-neighbour's current label.
  bool NearNeighbourLabel(size_t p, int alpha) const {
    const int w = pr_.width;
    auto near = [&](size_t q) { return std::abs(labels_[q] - alpha) <= 1; };
    return (pr_.lw_right[p] > 0 && near(p + 1)) || (pr_.lw_down[p] > 0 && near(p + w)) ||
           (p % w > 0 && pr_.lw_right[p - 1] > 0 && near(p - 1)) ||
           (p >= static_cast<size_t>(w) && pr_.lw_down[p - w] > 0 && near(p - w));
  }
  int moves_solved() const { return moves_solved_; }

  // Runs the expansion move for label alpha; returns the (negative) energy change
  // when the move was accepted, else 0.
  double Move(int alpha) {
    const int w = pr_.width;
    const float margin =
        options_.label_skip_margin ? static_cast<float>(*options_.label_skip_margin) : 0.0f;

    // 1. Pixels that may switch to alpha. A pixel is left out (kept at its label)
    //    when alpha is its label, outside its band, skipped by the margin rule, or
    //    when switching can never pay: C(p,α) − C(p,k_p) > Σ_q λw_pq·min(|k_p−α|,τ)
    //    bounds every possible gain on its edges (triangle inequality), so it keeps
    //    its label in every optimal move. That last rule is exact.
    active_.clear();
    const auto [pixels, num_pixels] = PixelsOf(alpha);
    for (size_t i = 0; i < num_pixels; ++i) {
      const size_t p = static_cast<size_t>(pixels[i]);
      const int k = labels_[p];
      if (k == alpha) continue;
      const float c_alpha = pr_.Cost(alpha, p);
      if (options_.label_skip_margin && c_alpha > best_cost_[p] + margin &&
          !NearNeighbourLabel(p, alpha)) {
        continue;
      }
      float edge_sum = pr_.lw_right[p] + pr_.lw_down[p];
      if (p % w > 0) edge_sum += pr_.lw_right[p - 1];
      if (p >= static_cast<size_t>(w)) edge_sum += pr_.lw_down[p - w];
      if (c_alpha - cur_cost_[p] > edge_sum * pr_.Truncated(k, alpha)) continue;
      node_[p] = static_cast<int>(active_.size());
      active_.push_back(static_cast<int>(p));
    }
    if (active_.empty()) return 0.0;
    ++moves_solved_;

    // 2. Kolmogorov-Zabih construction. x_p = 1 means "switch to alpha" (sink side).
    //    unary_[i] accumulates E_i(1) − E_i(0). For an edge between two free pixels
    //    with A = V(k_p,k_q), B = V(k_p,α), C = V(α,k_q), V(α,α) = 0:
    //    E = A + (C − A)·x_p − C·x_q + (B + C − A)·(1 − x_p)·x_q.
    //    GCGraph has no clear(), so each move builds a fresh graph with reserved
    //    capacity (the allocator hands back the previous move's blocks).
    const int num_nodes = static_cast<int>(active_.size());
    unary_.assign(num_nodes, 0.0);
    cv::detail::GCGraph<float> graph(num_nodes, 4 * num_nodes);
    for (int i = 0; i < num_nodes; ++i) graph.addVtx();
    int num_edges = 0;
    auto edge = [&](size_t p, size_t q, float lw) {
      const int np = node_[p];
      const int nq = node_[q];
      if (np < 0 && nq < 0) return;
      const int kp = labels_[p];
      const int kq = labels_[q];
      if (np >= 0 && nq >= 0) {
        const int a = pr_.Truncated(kp, kq);
        const int b = pr_.Truncated(kp, alpha);
        const int c = pr_.Truncated(alpha, kq);
        unary_[np] += static_cast<double>(lw) * (c - a);
        unary_[nq] -= static_cast<double>(lw) * c;
        const int cap = b + c - a;  // >= 0: truncated linear is a metric
        if (cap > 0) {
          graph.addEdges(np, nq, lw * static_cast<float>(cap), 0.0f);
          ++num_edges;
        }
      } else if (np >= 0) {
        unary_[np] += static_cast<double>(lw) * (pr_.Truncated(alpha, kq) - pr_.Truncated(kp, kq));
      } else {
        unary_[nq] += static_cast<double>(lw) * (pr_.Truncated(kp, alpha) - pr_.Truncated(kp, kq));
      }
    };
    for (int i = 0; i < num_nodes; ++i) {
      const size_t p = static_cast<size_t>(active_[i]);
      unary_[i] += static_cast<double>(pr_.Cost(alpha, p)) - cur_cost_[p];
      // Each edge once, from its left / upper end; the other end may be fixed.
      if (pr_.lw_right[p] > 0) edge(p, p + 1, pr_.lw_right[p]);
      if (pr_.lw_down[p] > 0) edge(p, p + w, pr_.lw_down[p]);
      if (p % w > 0 && pr_.lw_right[p - 1] > 0 && node_[p - 1] < 0) {
        edge(p - 1, p, pr_.lw_right[p - 1]);
      }
      if (p >= static_cast<size_t>(w) && pr_.lw_down[p - w] > 0 && node_[p - w] < 0) {
        edge(p - w, p, pr_.lw_down[p - w]);
      }
    }
    for (int i = 0; i < num_nodes; ++i) {
      const float d = static_cast<float>(unary_[i]);
      graph.addTermWeights(i, d > 0 ? d : 0.0f, d < 0 ? -d : 0.0f);
    }
    if (num_edges > 0) graph.maxFlow();

    // 3. Read the cut, then accept the move only if the exact energy drops (guards
    //    against floating-point ties; the cut is optimal up to rounding).
    changed_.clear();
    for (int i = 0; i < num_nodes; ++i) {
      const bool to_alpha = num_edges > 0 ? !graph.inSourceSegment(i) : unary_[i] < 0;
      if (to_alpha) changed_.push_back(active_[i]);
    }
    for (int p : active_) node_[p] = -1;
    if (changed_.empty()) return 0.0;

    for (int p : changed_) node_[p] = 0;  // marks "changed" while computing ΔE
    auto new_label = [&](size_t q) { return node_[q] == 0 ? alpha : labels_[q]; };
    double delta = 0.0;
    for (int pi : changed_) {
      const size_t p = static_cast<size_t>(pi);
      delta += static_cast<double>(pr_.Cost(alpha, p)) - cur_cost_[p];
      auto pair_delta = [&](size_t a, size_t b, float lw) {
        return static_cast<double>(lw) *
               (pr_.Truncated(new_label(a), new_label(b)) - pr_.Truncated(labels_[a], labels_[b]));
      };
      // An edge between two changed pixels is counted from its left / upper end.
      if (pr_.lw_right[p] > 0) delta += pair_delta(p, p + 1, pr_.lw_right[p]);
      if (pr_.lw_down[p] > 0) delta += pair_delta(p, p + w, pr_.lw_down[p]);
      if (p % w > 0 && pr_.lw_right[p - 1] > 0 && node_[p - 1] != 0) {
        delta += pair_delta(p - 1, p, pr_.lw_right[p - 1]);
      }
      if (p >= static_cast<size_t>(w) && pr_.lw_down[p - w] > 0 && node_[p - w] != 0) {
        delta += pair_delta(p - w, p, pr_.lw_down[p - w]);
      }
    }
    for (int p : changed_) node_[p] = -1;
    if (!(delta < 0.0)) return 0.0;
    for (int p : changed_) {
      labels_[p] = alpha;
      cur_cost_[p] = pr_.Cost(alpha, static_cast<size_t>(p));
    }
    return delta;
  }

 private:
  const MrfOptions& options_;
  const Problem& pr_;
  std::vector<int> labels_;
  std::vector<float> cur_cost_;   // C(p, labels_[p])
  std::vector<float> best_cost_;  // min_k C(p, k), for the skip margin
  std::vector<int> node_;         // graph node of a pixel in the current move, or -1
  std::vector<double> unary_;
  std::vector<int> active_;
  std::vector<int> changed_;
  std::vector<int> valid_pixels_;  // without a band
  std::vector<int> label_start_;   // with a band: label k's pixels are
  std::vector<int> label_pixels_;  // label_pixels_[label_start_[k] .. label_start_[k + 1])
  int moves_solved_ = 0;
};

}  // namespace

void MrfOptions::Validate() const {
  if (!(lambda >= 0.0) || !std::isfinite(lambda)) {
    throw OptionsError("MrfOptions.lambda", std::to_string(lambda) + " must be finite and >= 0");
  }
  if (truncation_labels < 1) {
    throw OptionsError("MrfOptions.truncation_labels",
                       std::to_string(truncation_labels) + " must be >= 1");
  }
  if (max_sweeps < 1) {
    throw OptionsError("MrfOptions.max_sweeps", std::to_string(max_sweeps) + " must be >= 1");
  }
  if (!(relative_tolerance >= 0.0 && relative_tolerance < 1.0)) {
    throw OptionsError("MrfOptions.relative_tolerance",
                       std::to_string(relative_tolerance) + " must be in [0, 1)");
  }
  if (label_skip_margin && !(*label_skip_margin > 0.0)) {
    throw OptionsError("MrfOptions.label_skip_margin",
                       std::to_string(*label_skip_margin) + " must be > 0 when set");
  }
}

EdgeWeights OrientationEdgeWeights(const cv::Mat& re, const cv::Mat& im, double sigma_w) {
  if (!(sigma_w > 0.0) || !std::isfinite(sigma_w)) {
    throw OptionsError("sigma_w", std::to_string(sigma_w) + " must be finite and > 0");
  }
  if (re.type() != CV_32F || im.type() != CV_32F || re.size() != im.size()) {
    throw MismatchError("orientation field", "re and im must be CV_32F maps of one size");
  }
  const float inv = static_cast<float>(1.0 / (2.0 * sigma_w * sigma_w));
  EdgeWeights w;
  w.right = cv::Mat::zeros(re.size(), CV_32F);
  w.down = cv::Mat::zeros(re.size(), CV_32F);
  for (int y = 0; y < re.rows; ++y) {
    const float* r0 = re.ptr<float>(y);
    const float* i0 = im.ptr<float>(y);
    const float* r1 = y + 1 < re.rows ? re.ptr<float>(y + 1) : nullptr;
    const float* i1 = y + 1 < re.rows ? im.ptr<float>(y + 1) : nullptr;
    float* wr = w.right.ptr<float>(y);
    float* wd = w.down.ptr<float>(y);
    for (int x = 0; x < re.cols; ++x) {
      if (x + 1 < re.cols) {
        const float dr = r0[x + 1] - r0[x];
        const float di = i0[x + 1] - i0[x];
        wr[x] = std::exp(-(dr * dr + di * di) * inv);
      }
      if (r1) {
        const float dr = r1[x] - r0[x];
        const float di = i1[x] - i0[x];
        wd[x] = std::exp(-(dr * dr + di * di) * inv);
      }
    }
  }
  return w;
}

cv::Mat WinnerTakeAll(const CostVolume& cost, const cv::Mat& valid_mask, const LabelBand& band) {
  MrfTerms terms;
  terms.valid_mask = valid_mask;
  terms.band = band;
  const Problem pr = BuildProblem(MrfOptions(), cost, terms);
  const size_t n = pr.size();
  std::vector<float> best(n, std::numeric_limits<float>::infinity());
  std::vector<int> label(n, kInvalidLabel);
  if (pr.band_lo.empty()) {
    for (int k = 0; k < pr.num_labels; ++k) {
      const float* slice = cost.data() + k * n;
      for (size_t p = 0; p < n; ++p) {
        if (pr.valid[p] && slice[p] < best[p]) {
          best[p] = slice[p];
          label[p] = k;
        }
      }
    }
  } else {
    // Only the band's labels are read.
    for (size_t p = 0; p < n; ++p) {
      if (!pr.valid[p]) continue;
      for (int k = pr.band_lo[p]; k <= pr.band_hi[p]; ++k) {
        const float c = pr.Cost(k, p);
        if (c < best[p]) {
          best[p] = c;
          label[p] = k;
        }
      }
    }
  }
  // NaN costs everywhere in the band leave no winner; take the band's first label.
  for (size_t p = 0; p < n; ++p) {
    if (pr.valid[p] && label[p] == kInvalidLabel) label[p] = pr.band_lo.empty() ? 0 : pr.band_lo[p];
  }
  cv::Mat out(pr.height, pr.width, CV_32S);
  for (int y = 0; y < pr.height; ++y) {
    std::copy(label.begin() + static_cast<size_t>(y) * pr.width,
              label.begin() + static_cast<size_t>(y + 1) * pr.width, out.ptr<int>(y));
  }
  return out;
}

double MrfEnergy(const MrfOptions& options, const CostVolume& cost, const MrfTerms& terms,
                 const cv::Mat& labels) {
  options.Validate();
  const Problem pr = BuildProblem(options, cost, terms);
  CheckMap(labels, "labels", CV_32S, cost);
  if (labels.empty()) throw MismatchError("labels", "empty label map");
  const std::vector<int> l = LabelsFromMat(pr, labels);
  CheckLabels(pr, l, "labels");
  return Energy(pr, l);
}

MrfResult SolveMrf(const MrfOptions& options, const CostVolume& cost, const MrfTerms& terms) {
  const Timer timer;
  options.Validate();
  const Problem pr = BuildProblem(options, cost, terms);

  cv::Mat init = terms.initial_labels.empty() ? WinnerTakeAll(cost, terms.valid_mask, terms.band)
                                              : terms.initial_labels;
  std::vector<int> labels = LabelsFromMat(pr, init);
  if (!pr.band_lo.empty()) {
    for (size_t p = 0; p < pr.size(); ++p) {
      if (pr.valid[p]) labels[p] = std::clamp(labels[p], pr.band_lo[p], pr.band_hi[p]);
    }
  }
  CheckLabels(pr, labels, "initial_labels");

  MrfResult result;
  MrfSummary& summary = result.summary;
  double energy = Energy(pr, labels);
  summary.initial_energy = energy;

  Expansion expansion(options, pr, std::move(labels));
  // A label whose last move saw the current labelling cannot improve it again
  // (the expansions of an alpha-expanded labelling are expansions of the one
  // before), so it is skipped until some other move changes the labelling.
  std::vector<long> tried_at(pr.num_labels, -1);
  long changes = 0;
  for (int sweep = 0; sweep < options.max_sweeps; ++sweep) {
    const double sweep_start = energy;
    for (int alpha = 0; alpha < pr.num_labels; ++alpha) {
      if (tried_at[alpha] == changes) continue;
      const double delta = expansion.Move(alpha);
      if (delta < 0.0) {
        energy += delta;
        ++changes;
        ++summary.moves_accepted;
      }
      tried_at[alpha] = changes;
    }
    // Re-sum to keep the reported energy free of accumulated rounding.
    energy = Energy(pr, expansion.labels());
    summary.sweep_energies.push_back(energy);
    ++summary.sweeps;
    if (sweep_start - energy <= options.relative_tolerance * std::abs(sweep_start)) break;
  }
  summary.final_energy = energy;
  summary.moves_solved = expansion.moves_solved();

  result.labels.create(pr.height, pr.width, CV_32S);
  const std::vector<int>& out = expansion.labels();
  for (int y = 0; y < pr.height; ++y) {
    std::copy(out.begin() + static_cast<size_t>(y) * pr.width,
              out.begin() + static_cast<size_t>(y + 1) * pr.width, result.labels.ptr<int>(y));
  }
  summary.seconds = timer.ElapsedSeconds();
  return result;
}

}  // namespace hair4d
