// Strand precision, recall, visibility and the follower on hand-made strands with known
// answers: straight strands 40 mm long along x, points 1 mm apart, 20 mm apart in y, in the
// plane z = 0.8 m.
#include "core/eval/strand_eval.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <functional>

#include "core/eval/depth_eval.h"  // kStrandSpacing_m

namespace hair4d {
namespace {

constexpr int kStrands = 4;
constexpr int kPointsPerStrand = 41;  // 40 segments of 1 mm
constexpr double kStrandLength_mm = 40.0;
constexpr double kStrandPitch_m = 20e-3;  // far beyond the 2 mm match distance
constexpr double kPlaneDepth_m = 0.8;
constexpr double kTolerance = 1e-6;           // shares of float32 lengths
constexpr double kLengthTolerance_mm = 1e-3;  // float32 points
constexpr double kMaxPositionError_m = 1e-7;  // float32 points

struct Truth {
  std::vector<Eigen::Vector3d> points;
  std::vector<std::vector<int>> lines;
};

// Strand s, point j at (j − 20 mm, s · pitch, depth), then moved by `move`.
Truth ParallelStrands(
    int count, double depth_m = kPlaneDepth_m,
    const std::function<Eigen::Vector3d(const Eigen::Vector3d&)>& move =
        [](const Eigen::Vector3d& p) { return p; }) {
  Truth truth;
  for (int s = 0; s < count; ++s) {
    std::vector<int> line;
    for (int j = 0; j < kPointsPerStrand; ++j) {
      line.push_back(static_cast<int>(truth.points.size()));
      truth.points.push_back(move(Eigen::Vector3d(1e-3 * (j - 20), s * kStrandPitch_m, depth_m)));
    }
    truth.lines.push_back(line);
  }
  return truth;
}

// The true strands as reconstructed strands (ids = polyline index), each point moved by `move`.
std::vector<ScoredStrand> AsReconstruction(
    const Truth& truth, const std::function<Eigen::Vector3d(const Eigen::Vector3d&)>& move =
                            [](const Eigen::Vector3d& p) { return p; }) {
  std::vector<ScoredStrand> strands;
  for (size_t l = 0; l < truth.lines.size(); ++l) {
    ScoredStrand strand{static_cast<int>(l), {}};
    for (int index : truth.lines[l])
      strand.points.push_back(move(truth.points[index]).cast<float>());
    strands.push_back(strand);
  }
  return strands;
}

// Every true piece visible: the strands' own points, 1 mm footprints (a piece's midpoint is
// 0.5 mm from a point at most).
SeenPoints SeenEverywhere(const Truth& truth) {
  SeenPoints seen;
  for (const Eigen::Vector3d& p : truth.points) {
    seen.points.push_back(p.cast<float>());
    seen.footprint_m.push_back(1e-3f);
  }
  return seen;
}

// A camera at the origin looking along +z, image x = world x, image y = world y, one pixel
// 0.4 mm at the plane; and the plane as its true depth.
constexpr double kFocal_px = 2000.0;
constexpr double kFootprint_mm = kPlaneDepth_m / kFocal_px * 1e3;
Camera PlaneCamera(int width, int height) {
  return LookAtCamera("cam0", width, height, kFocal_px, Eigen::Vector3d::Zero(),
                      Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, -1, 0));
}
SeenPoints SeenPlane(int width, int height) {
  SeenPoints seen;
  AddSeenPoints(PlaneCamera(width, height),
                cv::Mat(height, width, CV_32F, cv::Scalar(kPlaneDepth_m)), &seen);
  return seen;
}

Eigen::Vector3d RotatedAboutOwnMidpoint(const Eigen::Vector3d& p, double angle_deg) {
  // Each strand's midpoint is its point j = 20, at x = 0.
  const Eigen::Vector3d midpoint(0, p.y(), p.z());
  return midpoint +
         Eigen::AngleAxisd(angle_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()) * (p - midpoint);
}

TEST(ScoreStrandFrame, TrueStrandsAsTheReconstructionHavePrecisionAndRecallOne) {
  const Truth truth = ParallelStrands(kStrands);
  const StrandTruth scored = MakeStrandTruth(truth.points, truth.lines, SeenEverywhere(truth));
  const StrandFrameScores s = ScoreStrandFrame(AsReconstruction(truth), scored);
  EXPECT_EQ(s.strands, kStrands);
  EXPECT_NEAR(s.precision, 1.0, kTolerance);
  EXPECT_NEAR(s.recall, 1.0, kTolerance);
  EXPECT_NEAR(s.f_score, 1.0, kTolerance);
  EXPECT_NEAR(s.truth_visible_share, 1.0, kTolerance);
  EXPECT_NEAR(s.truth_length_mm, kStrands * kStrandLength_mm, kLengthTolerance_mm);
  EXPECT_NEAR(s.length_total_mm, kStrands * kStrandLength_mm, kLengthTolerance_mm);
  EXPECT_NEAR(s.length_median_mm, kStrandLength_mm, kLengthTolerance_mm);
  EXPECT_NEAR(s.length_p90_mm, kStrandLength_mm, kLengthTolerance_mm);
}

TEST(ScoreStrandFrame, StrandsShiftedThreeMillimetresSidewaysMatchNothing) {
  const Truth truth = ParallelStrands(kStrands);
  const StrandTruth scored = MakeStrandTruth(truth.points, truth.lines, SeenEverywhere(truth));
  const auto shifted = [](double dy_m) {
    return [dy_m](const Eigen::Vector3d& p) {
      return Eigen::Vector3d(p + Eigen::Vector3d(0, dy_m, 0));
    };
  };
  const StrandFrameScores far = ScoreStrandFrame(AsReconstruction(truth, shifted(3e-3)), scored);
  EXPECT_EQ(far.precision, 0.0);
  EXPECT_EQ(far.recall, 0.0);
  EXPECT_EQ(far.f_score, 0.0);
  // Within the 2 mm, everything matches.
  const StrandFrameScores near = ScoreStrandFrame(AsReconstruction(truth, shifted(1.5e-3)), scored);
  EXPECT_NEAR(near.precision, 1.0, kTolerance);
  EXPECT_NEAR(near.recall, 1.0, kTolerance);
}

TEST(ScoreStrandFrame, StrandsRotatedThirtyDegreesAboutTheirMidpointFailTheAngleTest) {
  const Truth truth = ParallelStrands(kStrands);
  const StrandTruth scored = MakeStrandTruth(truth.points, truth.lines, SeenEverywhere(truth));
  const StrandFrameScores thirty = ScoreStrandFrame(
      AsReconstruction(truth,
                       [](const Eigen::Vector3d& p) { return RotatedAboutOwnMidpoint(p, 30); }),
      scored);
  // The middle 8 mm lie within 2 mm of the truth, 30° off it.
  EXPECT_EQ(thirty.precision, 0.0);
  EXPECT_EQ(thirty.recall, 0.0);
  // 10° passes the angle test; the distance test keeps what lies within 2 mm / sin 10° =
  // 11.52 mm of the midpoint: of the segments (midpoints at 0.5, 1.5, ... mm from it) 24 of
  // 40; of the true strand 23 mm of 40, up to a piece's length (≤ kStrandSpacing_m).
  const StrandFrameScores ten = ScoreStrandFrame(
      AsReconstruction(truth,
                       [](const Eigen::Vector3d& p) { return RotatedAboutOwnMidpoint(p, 10); }),
      scored);
  EXPECT_NEAR(ten.precision, 24.0 / 40.0, kTolerance);
  const double reach_mm = kStrandMatchDistance_m / std::sin(10 * M_PI / 180) * 1e3;
  EXPECT_NEAR(ten.recall, 2 * reach_mm / kStrandLength_mm,
              kStrandSpacing_m * 1e3 / kStrandLength_mm);
}

TEST(ScoreStrandFrame, HalfTheTrueStrandsGiveHalfTheRecall) {
  const Truth truth = ParallelStrands(kStrands);
  const StrandTruth scored = MakeStrandTruth(truth.points, truth.lines, SeenEverywhere(truth));
  std::vector<ScoredStrand> half;
  for (const ScoredStrand& strand : AsReconstruction(truth)) {
    if (strand.id % 2 == 0) half.push_back(strand);
  }
  const StrandFrameScores s = ScoreStrandFrame(half, scored);
  EXPECT_NEAR(s.precision, 1.0, kTolerance);
  EXPECT_NEAR(s.recall, 0.5, kTolerance);
  EXPECT_NEAR(s.f_score, 2 * 0.5 / 1.5, kTolerance);
}

TEST(ScoreStrandFrame, NoStrandsIsAValidFrameWithoutPrecisionAndWithRecallZero) {
  const Truth truth = ParallelStrands(kStrands);
  const StrandTruth scored = MakeStrandTruth(truth.points, truth.lines, SeenEverywhere(truth));
  const StrandFrameScores s = ScoreStrandFrame({}, scored);
  EXPECT_EQ(s.strands, 0);
  EXPECT_TRUE(std::isnan(s.precision));
  EXPECT_TRUE(std::isnan(s.length_median_mm));
  EXPECT_EQ(s.recall, 0.0);
  EXPECT_TRUE(std::isnan(s.f_score));
}

TEST(MakeStrandTruth, PiecesAreVisibleWithinOnePixelFootprintOfAPixelCentre) {
  // A 20×20 image sees x, y in [−3.8, 3.8] mm at its pixel centres, 0.4 mm apart; only
  // strand 0 (y = 0, 0.2 mm from the nearest row) is in view. Its pieces' midpoints are
  // within a footprint of a pixel centre up to |x| = 3.8 + √(0.4² − 0.2²) = 4.146 mm: 8.29 mm
  // of strand, up to a piece's length (≤ kStrandSpacing_m).
  const double row_offset_mm = kFootprint_mm / 2;
  const double reach_mm = 9.5 * kFootprint_mm +
                          std::sqrt(kFootprint_mm * kFootprint_mm - row_offset_mm * row_offset_mm);
  const Truth truth = ParallelStrands(kStrands);
  const StrandTruth scored = MakeStrandTruth(truth.points, truth.lines, SeenPlane(20, 20));
  const StrandFrameScores s = ScoreStrandFrame(AsReconstruction(truth), scored);
  EXPECT_NEAR(s.truth_visible_length_mm, 2 * reach_mm, kStrandSpacing_m * 1e3);
  EXPECT_NEAR(s.truth_visible_share, s.truth_visible_length_mm / (kStrands * kStrandLength_mm),
              kTolerance);
  ASSERT_EQ(scored.visible.size(), scored.piece_midpoints.size());
  for (size_t k = 0; k < scored.visible.size(); ++k) {
    const Eigen::Vector3f& p = scored.piece_midpoints[k];
    const bool in_view = p.y() == 0.0f && std::abs(p.x()) <= reach_mm * 1e-3;
    EXPECT_EQ(scored.visible[k], in_view) << "piece " << k << " at x " << p.x() << " y " << p.y();
  }
}

TEST(ScoreStrandFrame, RecallCountsOnlyTheVisibleLength) {
  // Strand 0 of each of two layers: one on the seen plane, one 10 mm behind it.
  Truth truth = ParallelStrands(1);
  const Truth behind = ParallelStrands(1, kPlaneDepth_m + 0.01);
  std::vector<int> line;
  for (const Eigen::Vector3d& p : behind.points) {
    line.push_back(static_cast<int>(truth.points.size()));
    truth.points.push_back(p);
  }
  truth.lines.push_back(line);
  // 220×220 pixels see ±43.8 mm: all of the front strand.
  const StrandTruth scored = MakeStrandTruth(truth.points, truth.lines, SeenPlane(220, 220));
  const std::vector<ScoredStrand> both = AsReconstruction(truth);
  const StrandFrameScores front = ScoreStrandFrame({both[0]}, scored);
  EXPECT_NEAR(front.truth_visible_share, 0.5, kTolerance);
  EXPECT_NEAR(front.recall, 1.0, kTolerance);
  EXPECT_NEAR(front.precision, 1.0, kTolerance);
  const StrandFrameScores hidden = ScoreStrandFrame({both[1]}, scored);
  EXPECT_EQ(hidden.recall, 0.0);
  EXPECT_NEAR(hidden.precision, 1.0, kTolerance);  // a true strand, though none sees it
}

// Frame t of a moving, bending truth: the strands slide 0.5 mm/frame in y and sag along z.
Truth MovingTruth(int t) {
  return ParallelStrands(kStrands, kPlaneDepth_m, [t](const Eigen::Vector3d& p) {
    return Eigen::Vector3d(p.x(), p.y() + 0.5e-3 * t, p.z() + 2e-3 * t * t * std::sin(50 * p.x()));
  });
}

StrandTruth MovingStrandTruth(int t) {
  const Truth truth = MovingTruth(t);
  return MakeStrandTruth(truth.points, truth.lines, SeenEverywhere(truth));
}

void ExpectSamePoints(const std::vector<Eigen::Vector3f>& a, const std::vector<Eigen::Vector3f>& b,
                      double tolerance_m = kMaxPositionError_m) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_LE((a[i] - b[i]).norm(), tolerance_m) << "point " << i;
  }
}

TEST(StrandFollower, TruthFollowedByItselfHasNoDisplacementErrorAndTheTruthsPaths) {
  StrandFollower follower;
  for (int t = 0; t < 4; ++t) {
    const StrandFollower::Frame f =
        follower.Add(t, AsReconstruction(MovingTruth(t)), MovingStrandTruth(t));
    EXPECT_EQ(f.new_strands, t == 0 ? kStrands : 0);
    EXPECT_EQ(f.point_count_changes, 0);
    EXPECT_EQ(f.first.size(), t == 0 ? 0u : static_cast<size_t>(kStrands * kPointsPerStrand));
    ExpectSamePoints(f.current, f.current_truth);
    ExpectSamePoints(f.first, f.first_truth);
    EXPECT_EQ(f.window.size(), t < 2 ? 0u : 3u);
    for (size_t w = 0; w < f.window.size(); ++w) ExpectSamePoints(f.window[w], f.truth_window[w]);
  }
}

TEST(StrandFollower, AConstantOffsetAddedAfterTheFirstFrameIsTheDisplacementError) {
  const Eigen::Vector3d offset(1e-3, -2e-3, 2e-3);  // 3 mm
  StrandFollower follower;
  for (int t = 0; t < 3; ++t) {
    const StrandFollower::Frame f = follower.Add(
        t,
        AsReconstruction(
            MovingTruth(t),
            [&](const Eigen::Vector3d& p) { return Eigen::Vector3d(t > 0 ? p + offset : p); }),
        MovingStrandTruth(t));
    for (size_t i = 0; i < f.first.size(); ++i) {
      const Eigen::Vector3f error =
          (f.current[i] - f.first[i]) - (f.current_truth[i] - f.first_truth[i]);
      EXPECT_NEAR(error.norm(), 3e-3, 1e-6) << "frame " << t << " point " << i;
    }
  }
}

TEST(StrandFollower, NewIdsAreTiedWhenTheyAppearAndOtherPointCountsAreNotFollowed) {
  StrandFollower follower;
  const auto strands_of = [](int t, const std::vector<int>& ids) {
    std::vector<ScoredStrand> all = AsReconstruction(MovingTruth(t)), some;
    for (int id : ids) some.push_back(all[id]);
    return some;
  };
  StrandFollower::Frame f = follower.Add(0, strands_of(0, {0, 1}), MovingStrandTruth(0));
  EXPECT_EQ(f.new_strands, 2);
  std::vector<ScoredStrand> frame1 = strands_of(1, {0, 1, 2});
  frame1[1].points.pop_back();
  f = follower.Add(1, frame1, MovingStrandTruth(1));
  EXPECT_EQ(f.new_strands, 1);
  EXPECT_EQ(f.point_count_changes, 1);
  EXPECT_EQ(f.current.size(), static_cast<size_t>(kPointsPerStrand));  // strand 0
  f = follower.Add(2, strands_of(2, {0, 1, 2}), MovingStrandTruth(2));
  EXPECT_EQ(f.new_strands, 0);
  EXPECT_EQ(f.point_count_changes, 0);
  EXPECT_EQ(f.current.size(), static_cast<size_t>(3 * kPointsPerStrand));
  ExpectSamePoints(f.current, f.current_truth);
  // Only strand 0 was followed in frames 0, 1 and 2.
  ASSERT_EQ(f.window.size(), 3u);
  EXPECT_EQ(f.window[2].size(), static_cast<size_t>(kPointsPerStrand));
  // A gap in the frame numbers breaks every window.
  f = follower.Add(4, strands_of(3, {0, 1, 2}), MovingStrandTruth(3));
  EXPECT_TRUE(f.window.empty());
  EXPECT_EQ(f.current.size(), static_cast<size_t>(3 * kPointsPerStrand));
}

}  // namespace
}  // namespace hair4d

namespace hair4d {
namespace {

// A reconstructed strand 1.5 mm beside a true strand it runs along, with another true strand
// crossing at right angles 0.5 mm away (nearer): it matches the parallel one.
TEST(StrandEval, MatchesAParallelStrandWithinTwoMillimetresNotOnlyTheNearest) {
  Truth truth = ParallelStrands(1);
  std::vector<int> crossing;
  for (int j = 0; j < kPointsPerStrand; ++j) {
    crossing.push_back(static_cast<int>(truth.points.size()));
    truth.points.emplace_back(0.0, 1e-3 * (j - 20), kPlaneDepth_m - 0.5e-3 - 1.5e-3);
  }
  truth.lines.push_back(crossing);
  const StrandTruth scored = MakeStrandTruth(truth.points, truth.lines, SeenEverywhere(truth));
  // Along strand 0, 1.5 mm nearer the camera; only its middle (|x| ≤ 2 mm) is nearer the
  // crossing strand than the parallel one.
  const std::vector<ScoredStrand> strands = {AsReconstruction(
      {{truth.points.begin(), truth.points.begin() + kPointsPerStrand}, {truth.lines[0]}},
      [](const Eigen::Vector3d& p) {
        return Eigen::Vector3d(p + Eigen::Vector3d(0, 0, -1.5e-3));
      })[0]};
  EXPECT_NEAR(ScoreStrandFrame(strands, scored).precision, 1.0, kTolerance);
  // 2.5 mm beside it: no true strand within 2 mm runs its way (the crossing one is 2 mm off
  // only near x = 0, at right angles).
  const std::vector<ScoredStrand> far = {AsReconstruction(
      {{truth.points.begin(), truth.points.begin() + kPointsPerStrand}, {truth.lines[0]}},
      [](const Eigen::Vector3d& p) {
        return Eigen::Vector3d(p + Eigen::Vector3d(0, 0, -2.5e-3));
      })[0]};
  EXPECT_NEAR(ScoreStrandFrame(far, scored).precision, 0.0, kTolerance);
}

}  // namespace
}  // namespace hair4d
