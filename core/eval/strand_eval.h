// Scores of reconstructed hair strands against synthetic ground truth, per frame and over
// time (ALGORITHM.md §9 and §11; docs/FORMATS.md, eval.json "strands"). World frame, metres
// in; millimetres and degrees out. Compute only; no file I/O.
//
// A piece of strand matches the other side's strands when some strand lies within
// kStrandMatchDistance_m (2 mm) of it with a tangent within kStrandMatchAngle_deg (20°) of its
// direction, sign-free: among the kStrandMatchCandidates samples (0.5 mm apart) nearest to
// it, one within 2 mm whose segment's tangent is within 20°. Not only the nearest segment: in
// dense or curly hair the nearest strand within 2 mm often crosses the one seen (on the back
// rig's curls, 31 % of the oriented points pass the nearest-segment test and 74 % of the
// traced strand length the any-strand one; docs/notes/2026-12-20-strands.md).
//   precision  the share of the reconstructed strands' length that matches the true strands:
//              each segment is judged at its midpoint and weighs its length;
//   recall     the share of the true strands' visible length that matches the reconstructed
//              strands: the pieces between consecutive samples of a true strand (SampleStrands,
//              kStrandSpacing_m apart; every polyline point is a sample, so a piece lies on one
//              segment), each judged at its midpoint with its segment's tangent and weighing its
//              length (judged at a sample itself, a polyline point would be as near to the
//              segment before it as to its own, whose tangent may differ by more than 20°);
//   visible    a true piece is visible when the nearest point a camera sees at a pixel
//              centre (the back-projected valid pixels of the true depth maps, all cameras)
//              lies within one pixel footprint of its midpoint (depth / focal length). Why one
//              footprint: the synthetic renderer draws strands 0.6 px wide, so the point a
//              pixel centre hits lies within 0.3 px of its strand, and a strand crossing the
//              image is hit about every 1 / 0.6 ≈ 1.7 px of its length; within one
//              footprint of the hits covers the stretch of strand between them, the length
//              the camera samples, while reaching at most one pixel into the hair behind the
//              visible surface. A fixed 0.5 mm would cover about half of a seen strand at
//              640×480 (1 mm footprint at 0.85 m), and at 160×120 (4 mm) would often miss
//              the very strand a pixel centre hits.
// Over time, StrandFollower ties each reconstructed strand point, at the first frame its
// strand is scored, to the true sample nearest to it, and finds that material point again in
// later frames (LocateSamples): the displacement error and jitter of
// temporal/temporal_metrics.h (ScoreDisplacement, MeanJitter) then apply as to mesh vertices.
#pragma once

#include <Eigen/Core>
#include <map>
#include <opencv2/core.hpp>
#include <vector>

#include "core/eval/strand_distance.h"
#include "core/geometry/camera.h"

namespace hair4d {

// A piece of strand matches within this distance of the other side's strands, metres.
constexpr double kStrandMatchDistance_m = 2e-3;
// ... and within this angle of that strand's tangent, degrees (sign-free).
constexpr double kStrandMatchAngle_deg = 20.0;
// Nearest samples of the other side searched for a match: of the true strands, 64 (0.5 mm
// apart: a few strands' worth of the 2 mm ball in dense hair); of the reconstructed strands,
// which run at least 1.5 mm apart, 16.
constexpr int kStrandMatchCandidates = 64;
constexpr int kReconstructedMatchCandidates = 16;

// A reconstructed strand as scored: its id and its points (world frame, metres, ≥ 2 for a
// length; fewer count as no length).
struct ScoredStrand {
  int id = 0;
  std::vector<Eigen::Vector3f> points;
};

// The surface points cameras see at their pixel centres, each with its pixel footprint.
struct SeenPoints {
  std::vector<Eigen::Vector3f> points;  // world frame, metres
  std::vector<float> footprint_m;       // depth / focal length: pixel-centre spacing there, m
};

// Adds the back-projected valid (finite, > 0) pixels of one camera's true depth map (CV_32F).
void AddSeenPoints(const Camera& camera, const cv::Mat& true_depth_m, SeenPoints* seen);

// One frame's true strands as the strand scores use them.
struct StrandTruth {
  StrandDistance distance;  // the strands; samples kStrandSpacing_m apart (material points)
  std::vector<Eigen::Vector3f> sample_tangents;  // unit tangent of each sample's segment
  // The pieces between consecutive samples of each strand (see recall above).
  std::vector<Eigen::Vector3f> piece_midpoints;  // world frame, metres
  std::vector<Eigen::Vector3f> piece_tangents;   // unit tangent of the piece's segment
  std::vector<double> piece_length_m;
  std::vector<bool> visible;  // seen by some camera (see above)
};

// The true strands (polylines over `points`) of a frame, with visibility from `seen`.
StrandTruth MakeStrandTruth(const std::vector<Eigen::Vector3d>& points,
                            const std::vector<std::vector<int>>& lines, const SeenPoints& seen);

struct StrandFrameScores {
  int strands = 0;              // strands scored
  double length_total_mm = 0;   // their summed length
  double length_median_mm = 0;  // per strand; NaN without strands
  double length_p90_mm = 0;     // NaN without strands
  double precision = 0;         // NaN without reconstructed length
  double truth_length_mm = 0;   // every true strand
  double truth_visible_length_mm = 0;
  double truth_visible_share = 0;  // visible / all true length; NaN without true length
  double recall = 0;               // NaN without visible true length
  double f_score = 0;              // FScore(precision, recall) of depth_eval.h
};

StrandFrameScores ScoreStrandFrame(const std::vector<ScoredStrand>& strands,
                                   const StrandTruth& truth);

// Follows reconstructed strands through the frames of a sequence, by id; frames are added in
// increasing order. A strand is tied to the truth at the first frame it is added in; in a
// later frame it is followed when it has the point count it had then (a strand keeps its id
// and point count while carried through time; other counts are counted, not followed).
class StrandFollower {
 public:
  // What one frame adds.
  struct Frame {
    // Each followed point of a strand tied in an earlier frame: its position in the tie
    // frame and now, and the true material point's, as ScoreDisplacement takes them.
    std::vector<Eigen::Vector3f> first, current, first_truth, current_truth;
    // The points of strands followed in this frame and in the two frames before it (frame
    // numbers consecutive): window[0], [1], [2] = frames t − 2, t − 1, t, as MeanJitter
    // takes them; empty when there are none. truth_window: their true material points.
    std::vector<std::vector<Eigen::Vector3f>> window, truth_window;
    int new_strands = 0;          // strands tied in this frame (ids not seen before)
    int point_count_changes = 0;  // strands not followed: point count other than at their tie
  };

  // `strands`: the frame's active strands (ids unique); `truth`: the frame's true strands,
  // the same strands (polyline order, point counts) in every frame.
  Frame Add(int frame, const std::vector<ScoredStrand>& strands, const StrandTruth& truth);

 private:
  struct Followed {
    std::vector<StrandSample> samples;  // the true material point of each point
    std::vector<Eigen::Vector3f> first, first_truth;
    // The last two frames the strand was followed in, most recent last.
    std::vector<int> frames;
    std::vector<std::vector<Eigen::Vector3f>> points, truth;
  };
  // Ties `strands` (ids not seen before) to the nearest true samples; returns how many.
  int Tie(int frame, const std::vector<const ScoredStrand*>& strands, const StrandDistance& truth);
  // Adds a tied strand of the tie's point count to `out`.
  static void Follow(int frame, const ScoredStrand& strand, const StrandDistance& truth,
                     Followed* followed, Frame* out);
  // Keeps the last two frames of a followed strand.
  static void Remember(int frame, const std::vector<Eigen::Vector3f>& points,
                       const std::vector<Eigen::Vector3f>& truth, Followed* followed);

  std::map<int, Followed> strands_;
};

}  // namespace hair4d
