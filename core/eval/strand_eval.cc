#include "core/eval/strand_eval.h"

#include <cassert>
#include <cmath>
#include <limits>

#include "core/eval/depth_eval.h"
#include "core/geometry/nearest_neighbors.h"
#include "core/util/statistics.h"

namespace hair4d {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool ValidDepth(float z) { return std::isfinite(z) && z > 0.0f; }

// Unit tangent of the segment each sample of `strands` lies on.
std::vector<Eigen::Vector3f> SampleTangents(const StrandDistance& strands) {
  const StrandSamples& samples = strands.samples();
  std::vector<Eigen::Vector3f> tangents(samples.points.size(), Eigen::Vector3f::Zero());
  for (size_t i = 0; i < samples.samples.size(); ++i) {
    const StrandSample& s = samples.samples[i];
    const std::vector<int>& line = strands.lines()[s.line];
    if (s.segment + 1 >= static_cast<int>(line.size())) continue;
    const Eigen::Vector3d d =
        strands.points()[line[s.segment + 1]] - strands.points()[line[s.segment]];
    if (d.norm() > 0) tangents[i] = d.normalized().cast<float>();
  }
  return tangents;
}

// The share of the weights of the pieces (`queries` with unit `directions`) that match
// `strands`: some sample among their `candidates` nearest lies within 2 mm and has a tangent
// within 20° (sign-free). NaN when the weights sum to 0.
double MatchedShare(const StrandDistance& strands, const std::vector<Eigen::Vector3f>& tangents,
                    const std::vector<Eigen::Vector3f>& queries,
                    const std::vector<Eigen::Vector3f>& directions,
                    const std::vector<double>& weights, int candidates) {
  double total = 0;
  for (double w : weights) total += w;
  if (!(total > 0)) return kNaN;
  if (strands.samples().points.empty()) return 0.0;
  const int k =
      std::min<int>(kStrandMatchCandidates, static_cast<int>(strands.samples().points.size()));
  const auto hits = strands.index().KNearest(queries, k);
  const float cos_max = static_cast<float>(std::cos(kStrandMatchAngle_deg * M_PI / 180.0));
  double matched = 0;
  for (size_t q = 0; q < queries.size(); ++q) {
    for (int i = 0; i < k; ++i) {
      const auto& hit = hits[q * k + i];
      if (hit.index < 0 || hit.distance_m > kStrandMatchDistance_m) break;
      if (std::abs(tangents[hit.index].dot(directions[q])) >= cos_max) {
        matched += weights[q];
        break;
      }
    }
  }
  return matched / total;
}

// Precision: each segment of positive length at its midpoint, weighted by its length.
double StrandPrecision(const std::vector<ScoredStrand>& strands, const StrandTruth& truth) {
  std::vector<Eigen::Vector3f> midpoints, directions;
  std::vector<double> lengths;
  for (const ScoredStrand& strand : strands) {
    for (size_t k = 1; k < strand.points.size(); ++k) {
      const Eigen::Vector3f d = strand.points[k] - strand.points[k - 1];
      if (!(d.norm() > 0)) continue;
      midpoints.push_back(0.5f * (strand.points[k] + strand.points[k - 1]));
      directions.push_back(d.normalized());
      lengths.push_back(d.norm());
    }
  }
  return MatchedShare(truth.distance, truth.sample_tangents, midpoints, directions, lengths,
                      kStrandMatchCandidates);
}

// Recall: each visible true piece against the reconstructed strands, weighted by its length.
double StrandRecall(const std::vector<ScoredStrand>& strands, const StrandTruth& truth) {
  std::vector<Eigen::Vector3d> points;
  std::vector<std::vector<int>> lines;
  for (const ScoredStrand& strand : strands) {
    std::vector<int> line;
    for (const Eigen::Vector3f& p : strand.points) {
      line.push_back(static_cast<int>(points.size()));
      points.push_back(p.cast<double>());
    }
    lines.push_back(std::move(line));
  }
  const StrandDistance reconstructed(points, lines, kStrandSpacing_m);
  std::vector<Eigen::Vector3f> queries, tangents;
  std::vector<double> weights;
  for (size_t k = 0; k < truth.piece_midpoints.size(); ++k) {
    if (!truth.visible[k]) continue;
    queries.push_back(truth.piece_midpoints[k]);
    tangents.push_back(truth.piece_tangents[k]);
    weights.push_back(truth.piece_length_m[k]);
  }
  return MatchedShare(reconstructed, SampleTangents(reconstructed), queries, tangents, weights,
                      kReconstructedMatchCandidates);
}

// The pieces between consecutive samples of each strand of `truth.distance`.
void AddPieces(StrandTruth* truth) {
  const StrandDistance& strands = truth->distance;
  const StrandSamples& samples = strands.samples();
  for (size_t k = 0; k + 1 < samples.points.size(); ++k) {
    const StrandSample& s = samples.samples[k];
    if (samples.samples[k + 1].line != s.line) continue;
    const std::vector<int>& line = strands.lines()[s.line];
    const Eigen::Vector3d d =
        strands.points()[line[s.segment + 1]] - strands.points()[line[s.segment]];
    truth->piece_midpoints.push_back(0.5f * (samples.points[k] + samples.points[k + 1]));
    truth->piece_tangents.push_back(d.norm() > 0 ? Eigen::Vector3f(d.normalized().cast<float>())
                                                 : Eigen::Vector3f::Zero());
    truth->piece_length_m.push_back((samples.points[k + 1] - samples.points[k]).norm());
  }
}

std::vector<bool> Visible(const std::vector<Eigen::Vector3f>& points, const SeenPoints& seen) {
  std::vector<bool> visible(points.size(), false);
  if (seen.points.empty()) return visible;
  const NearestNeighbors3d index(seen.points);
  const std::vector<NearestNeighbors3d::Neighbor> nearest = index.Nearest(points);
  for (size_t k = 0; k < nearest.size(); ++k) {
    visible[k] =
        nearest[k].index >= 0 && nearest[k].distance_m <= seen.footprint_m[nearest[k].index];
  }
  return visible;
}

}  // namespace

void AddSeenPoints(const Camera& camera, const cv::Mat& true_depth_m, SeenPoints* seen) {
  const double focal_px = 0.5 * (camera.fx + camera.fy);
  for (int y = 0; y < true_depth_m.rows; ++y) {
    const float* z = true_depth_m.ptr<float>(y);
    for (int x = 0; x < true_depth_m.cols; ++x) {
      if (!ValidDepth(z[x])) continue;
      seen->points.push_back(camera.BackProject(Eigen::Vector2d(x, y), z[x]).cast<float>());
      seen->footprint_m.push_back(static_cast<float>(z[x] / focal_px));
    }
  }
}

StrandTruth MakeStrandTruth(const std::vector<Eigen::Vector3d>& points,
                            const std::vector<std::vector<int>>& lines, const SeenPoints& seen) {
  StrandTruth truth{StrandDistance(points, lines, kStrandSpacing_m), {}, {}, {}, {}, {}};
  truth.sample_tangents = SampleTangents(truth.distance);
  AddPieces(&truth);
  truth.visible = Visible(truth.piece_midpoints, seen);
  return truth;
}

StrandFrameScores ScoreStrandFrame(const std::vector<ScoredStrand>& strands,
                                   const StrandTruth& truth) {
  StrandFrameScores scores;
  scores.strands = static_cast<int>(strands.size());
  std::vector<double> lengths_mm;
  for (const ScoredStrand& strand : strands) {
    double length = 0;
    for (size_t k = 1; k < strand.points.size(); ++k) {
      length += (strand.points[k] - strand.points[k - 1]).norm();
    }
    lengths_mm.push_back(length * 1e3);
    scores.length_total_mm += length * 1e3;
  }
  scores.length_p90_mm = Quantile(lengths_mm, 0.9);
  scores.length_median_mm = Quantile(lengths_mm, 0.5);
  scores.precision = StrandPrecision(strands, truth);

  for (size_t k = 0; k < truth.piece_length_m.size(); ++k) {
    scores.truth_length_mm += truth.piece_length_m[k] * 1e3;
    if (truth.visible[k]) scores.truth_visible_length_mm += truth.piece_length_m[k] * 1e3;
  }
  scores.truth_visible_share =
      scores.truth_length_mm > 0 ? scores.truth_visible_length_mm / scores.truth_length_mm : kNaN;
  scores.recall = StrandRecall(strands, truth);
  scores.f_score = FScore(scores.precision, scores.recall);
  return scores;
}

void StrandFollower::Remember(int frame, const std::vector<Eigen::Vector3f>& points,
                              const std::vector<Eigen::Vector3f>& truth, Followed* followed) {
  followed->frames.push_back(frame);
  followed->points.push_back(points);
  followed->truth.push_back(truth);
  if (followed->frames.size() > 2) {
    followed->frames.erase(followed->frames.begin());
    followed->points.erase(followed->points.begin());
    followed->truth.erase(followed->truth.begin());
  }
}

int StrandFollower::Tie(int frame, const std::vector<const ScoredStrand*>& strands,
                        const StrandDistance& truth) {
  if (truth.samples().points.empty()) return 0;  // nothing to tie to
  std::vector<Eigen::Vector3f> points;
  for (const ScoredStrand* strand : strands) {
    points.insert(points.end(), strand->points.begin(), strand->points.end());
  }
  const std::vector<NearestNeighbors3d::Neighbor> nearest = truth.index().Nearest(points);
  size_t next = 0;
  for (const ScoredStrand* strand : strands) {
    Followed followed;
    for (size_t k = 0; k < strand->points.size(); ++k, ++next) {
      assert(nearest[next].index >= 0);
      followed.samples.push_back(truth.samples().samples[nearest[next].index]);
    }
    followed.first = strand->points;
    followed.first_truth = LocateSamples(followed.samples, truth.points(), truth.lines());
    Remember(frame, followed.first, followed.first_truth, &followed);
    strands_.emplace(strand->id, std::move(followed));
  }
  return static_cast<int>(strands.size());
}

void StrandFollower::Follow(int frame, const ScoredStrand& strand, const StrandDistance& truth,
                            Followed* followed, Frame* out) {
  const std::vector<Eigen::Vector3f> truth_now =
      LocateSamples(followed->samples, truth.points(), truth.lines());
  out->first.insert(out->first.end(), followed->first.begin(), followed->first.end());
  out->current.insert(out->current.end(), strand.points.begin(), strand.points.end());
  out->first_truth.insert(out->first_truth.end(), followed->first_truth.begin(),
                          followed->first_truth.end());
  out->current_truth.insert(out->current_truth.end(), truth_now.begin(), truth_now.end());
  const bool consecutive = followed->frames.size() == 2 && followed->frames[0] == frame - 2 &&
                           followed->frames[1] == frame - 1;
  if (consecutive) {
    if (out->window.empty()) {
      out->window.resize(3);
      out->truth_window.resize(3);
    }
    const std::vector<Eigen::Vector3f>* path[3] = {&followed->points[0], &followed->points[1],
                                                   &strand.points};
    const std::vector<Eigen::Vector3f>* truth_path[3] = {&followed->truth[0], &followed->truth[1],
                                                         &truth_now};
    for (int t = 0; t < 3; ++t) {
      out->window[t].insert(out->window[t].end(), path[t]->begin(), path[t]->end());
      out->truth_window[t].insert(out->truth_window[t].end(), truth_path[t]->begin(),
                                  truth_path[t]->end());
    }
  }
  Remember(frame, strand.points, truth_now, followed);
}

StrandFollower::Frame StrandFollower::Add(int frame, const std::vector<ScoredStrand>& strands,
                                          const StrandTruth& truth) {
  Frame out;
  std::vector<const ScoredStrand*> new_strands;
  for (const ScoredStrand& strand : strands) {
    auto it = strands_.find(strand.id);
    if (it == strands_.end()) {
      if (!strand.points.empty()) new_strands.push_back(&strand);
    } else if (strand.points.size() != it->second.first.size()) {
      ++out.point_count_changes;
    } else {
      Follow(frame, strand, truth.distance, &it->second, &out);
    }
  }
  out.new_strands = Tie(frame, new_strands, truth.distance);
  return out;
}

}  // namespace hair4d
