#include "temporal/strand_tracker.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <functional>
#include <random>

#include "core/util/error.h"

namespace hair4d {
namespace {

using Motion = std::function<Eigen::Vector3f(const Eigen::Vector3f&, int frame)>;

// Rest curves in the plane z = 0.5 m: x = x0 + a·sin(y / 0.02), y in [0, 40 mm].
Eigen::Vector3f Rest(float x0, float y) { return {x0 + 0.002f * std::sin(y / 0.02f), y, 0.5f}; }
const std::vector<float> kLanes = {0.0f, 0.006f, 0.012f};

// The frame's oriented points: the curves moved by `motion`, with ±0.2 mm scatter.
OrientedPoints Cloud(const Motion& motion, int frame, unsigned seed) {
  std::mt19937 rng(seed + 17 * frame);
  std::uniform_real_distribution<float> jitter(-0.0002f, 0.0002f);
  OrientedPoints points;
  for (float x0 : kLanes) {
    for (float y = 0; y <= 0.04f; y += 0.00025f) {
      for (int lane = 0; lane < 3; ++lane) {
        const Eigen::Vector3f p = motion(Rest(x0, y), frame);
        const Eigen::Vector3f t = (motion(Rest(x0, y + 1e-4f), frame) - p).normalized();
        points.positions.push_back(p + Eigen::Vector3f(jitter(rng), jitter(rng), jitter(rng)));
        points.directions.push_back(t);
        points.confidence.push_back(0.5f);
        points.view.push_back(0);
      }
    }
  }
  return points;
}

// A template: a grid of vertices 2 mm apart over the curves, moved the same way.
std::vector<Eigen::Vector3f> Template(const Motion& motion, int frame) {
  std::vector<Eigen::Vector3f> vertices;
  for (float x = -0.006f; x <= 0.02f; x += 0.002f) {
    for (float y = -0.004f; y <= 0.044f; y += 0.002f) {
      vertices.push_back(motion({x, y, 0.5f}, frame));
    }
  }
  return vertices;
}

// Distance from p to the nearest moved curve.
double DistanceToCurves(const Eigen::Vector3f& p, const Motion& motion, int frame) {
  double best = 1e9;
  for (float x0 : kLanes) {
    for (float y = -0.005f; y <= 0.045f; y += 0.00005f) {
      best = std::min<double>(best, (motion(Rest(x0, y), frame) - p).norm());
    }
  }
  return best;
}

struct TrackedStrands {
  std::vector<StrandSet> frames;
};

TrackedStrands Track(const Motion& motion, int frames, bool with_template,
                     StrandTrackerOptions options = {}) {
  TrackedStrands run;
  for (int f = 0; f < frames; ++f) {
    const std::vector<Eigen::Vector3f> before =
        with_template && f > 0 ? Template(motion, f - 1) : std::vector<Eigen::Vector3f>{};
    const std::vector<Eigen::Vector3f> now =
        with_template && f > 0 ? Template(motion, f) : std::vector<Eigen::Vector3f>{};
    run.frames.push_back(StepStrands(f == 0 ? nullptr : &run.frames.back(), f, f * 0.01,
                                     Cloud(motion, f, 5), before, now, false, options));
  }
  return run;
}

void ExpectOnCurvesWithSameIds(const TrackedStrands& run, const Motion& motion,
                               double tolerance_m) {
  const StrandSet& first = run.frames.front();
  ASSERT_FALSE(first.strands.empty());
  for (const StrandSet& set : run.frames) {
    ASSERT_EQ(set.strands.size(), first.strands.size()) << "frame " << set.frame;
    for (size_t s = 0; s < set.strands.size(); ++s) {
      EXPECT_EQ(set.strands[s].id, first.strands[s].id);
      EXPECT_TRUE(set.strands[s].active) << "frame " << set.frame << " strand " << s;
      ASSERT_EQ(set.strands[s].points.size(), first.strands[s].points.size());
      for (const auto& p : set.strands[s].points) {
        EXPECT_LT(DistanceToCurves(p, motion, set.frame), tolerance_m) << "frame " << set.frame;
      }
    }
  }
}

TEST(StrandTracker, RigidMotionKeepsStrandsOnTheMovedCurvesWithTheirIds) {
  // 2° and 1.5 mm per frame.
  const Motion rigid = [](const Eigen::Vector3f& p, int f) {
    const Eigen::Vector3f centre(0.006f, 0.02f, 0.5f);
    const Eigen::AngleAxisf r(0.035f * f, Eigen::Vector3f(0.3f, 0.2f, 1.0f).normalized());
    return Eigen::Vector3f(r * (p - centre) + centre + Eigen::Vector3f(0.0015f * f, 0, 0));
  };
  StrandTrackerOptions options;
  options.keyframe_interval = 0;
  const TrackedStrands run = Track(rigid, 8, true, options);
  ExpectOnCurvesWithSameIds(run, rigid, 0.0004);
  // Velocity: the carried motion, in m/s (1.5 mm per 10 ms plus the turn).
  const Strand& s = run.frames[4].strands[0];
  EXPECT_GT(s.velocity[0].norm(), 0.1);
  EXPECT_LT(s.velocity[0].norm(), 0.3);
}

TEST(StrandTracker, BendingMotionKeepsStrandsOnTheBentCurves) {
  // x += 3·f·y² (a bend that grows to 3.4 mm at the tips by frame 7).
  const Motion bend = [](const Eigen::Vector3f& p, int f) {
    return Eigen::Vector3f(p.x() + 3.0f * f * p.y() * p.y(), p.y(),
                           p.z() + 0.5f * f * p.y() * p.y());
  };
  StrandTrackerOptions options;
  options.keyframe_interval = 0;
  ExpectOnCurvesWithSameIds(Track(bend, 8, true, options), bend, 0.0004);
}

TEST(StrandTracker, WithoutATemplateRefinementFollowsSlowMotion) {
  // 0.1 mm per frame sideways, no template: the pull alone keeps up.
  const Motion slide = [](const Eigen::Vector3f& p, int f) {
    return Eigen::Vector3f(p.x() + 0.0001f * f, p.y(), p.z());
  };
  StrandTrackerOptions options;
  options.keyframe_interval = 0;
  ExpectOnCurvesWithSameIds(Track(slide, 10, false, options), slide, 0.0006);
}

TEST(StrandTracker, StrandsWithoutSupportTurnInactiveAndKeepTheirIds) {
  const Motion still = [](const Eigen::Vector3f& p, int) { return p; };
  StrandTrackerOptions options;
  options.keyframe_interval = 0;
  options.retire_after_frames = 2;
  const StrandSet first = StepStrands(nullptr, 0, 0, Cloud(still, 0, 1), {}, {}, false, options);
  ASSERT_FALSE(first.strands.empty());
  StrandStepSummary summary;
  // One frame without points: still active; a second: retired.
  const StrandSet gap =
      StepStrands(&first, 1, 0.01, OrientedPoints{}, {}, {}, false, options, &summary);
  EXPECT_EQ(gap.NumActive(), static_cast<int>(first.strands.size()));
  EXPECT_EQ(summary.unsupported, static_cast<int>(first.strands.size()));
  EXPECT_EQ(summary.retired, 0);
  const StrandSet empty =
      StepStrands(&gap, 2, 0.02, OrientedPoints{}, {}, {}, false, options, &summary);
  ASSERT_EQ(empty.strands.size(), first.strands.size());
  EXPECT_EQ(empty.NumActive(), 0);
  EXPECT_EQ(summary.retired, static_cast<int>(first.strands.size()));
  // Inactive for good: the hair coming back gets new strands, with new ids.
  const StrandSet back =
      StepStrands(&empty, 3, 0.03, Cloud(still, 3, 1), {}, {}, true, options, &summary);
  EXPECT_GT(summary.born, 0);
  EXPECT_EQ(back.NumActive(), summary.born);
  for (size_t s = 0; s < first.strands.size(); ++s) {
    EXPECT_EQ(back.strands[s].id, first.strands[s].id);
    EXPECT_FALSE(back.strands[s].active);
    EXPECT_EQ(back.strands[s].points.size(), first.strands[s].points.size());
  }
  for (size_t s = first.strands.size(); s < back.strands.size(); ++s) {
    EXPECT_GE(back.strands[s].id, first.next_id);
  }
}

TEST(StrandTracker, RetiredStrandsLeaveTheSetAfterForgetAfterFrames) {
  const Motion still = [](const Eigen::Vector3f& p, int) { return p; };
  StrandTrackerOptions options;
  options.keyframe_interval = 0;
  options.retire_after_frames = 2;
  options.forget_after_frames = 3;
  StrandSet set = StepStrands(nullptr, 0, 0, Cloud(still, 0, 1), {}, {}, false, options);
  const size_t n = set.strands.size();
  ASSERT_GT(n, 0u);
  StrandStepSummary summary;
  for (int f = 1; f <= 5; ++f) {
    set = StepStrands(&set, f, 0.01 * f, OrientedPoints{}, {}, {}, false, options, &summary);
    // Retired at frame 2; in the set up to frame 4, gone at frame 5 (2 + 3 unsupported).
    EXPECT_EQ(set.strands.size(), f < 5 ? n : 0u) << f;
  }
  EXPECT_EQ(summary.forgotten, static_cast<int>(n));
  // Ids are not given again.
  set = StepStrands(&set, 6, 0.06, Cloud(still, 6, 1), {}, {}, true, options);
  ASSERT_FALSE(set.strands.empty());
  EXPECT_GE(set.strands.front().id, static_cast<int>(n));
}

TEST(StrandTracker, KeyFramesAddStrandsOnlyWhereNoneRuns) {
  const Motion still = [](const Eigen::Vector3f& p, int) { return p; };
  StrandTrackerOptions options;
  options.keyframe_interval = 2;
  StrandStepSummary summary;
  const StrandSet f0 = StepStrands(nullptr, 0, 0, Cloud(still, 0, 1), {}, {}, false, options);
  const StrandSet f1 =
      StepStrands(&f0, 1, 0.01, Cloud(still, 1, 1), {}, {}, false, options, &summary);
  EXPECT_FALSE(summary.key_frame);
  const StrandSet f2 =
      StepStrands(&f1, 2, 0.02, Cloud(still, 2, 1), {}, {}, false, options, &summary);
  EXPECT_TRUE(summary.key_frame);
  // The same hair, already covered: at most a stray short strand is added.
  EXPECT_LE(summary.born, 1);
  EXPECT_EQ(f2.strands.size(), f0.strands.size() + summary.born);
}

TEST(StrandTracker, TemplatesOfDifferentSizesAreAnError) {
  EXPECT_THROW(StepStrands(nullptr, 0, 0, OrientedPoints{}, {Eigen::Vector3f::Zero()}, {}, false,
                           StrandTrackerOptions{}),
               MismatchError);
}

}  // namespace
}  // namespace hair4d
