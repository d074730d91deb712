#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <optional>
#include <random>

#include "core/util/error.h"
#include "temporal/sequence_tracker.h"
#include "temporal/state_codec.h"
#include "temporal/trajectory_filter.h"

namespace hair4d {
namespace {

constexpr double kStep_m = 0.0005;  // dense surface spacing (the per-frame "depth mesh")
constexpr int kSide = 121;          // 6 cm × 6 cm

Eigen::Vector3d Sheet(double x, double y) {
  return {x, y, 0.8 + 0.006 * std::sin(x * 160) * std::sin(y * 150)};
}

struct Surface {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<int, 3>> triangles;
  SurfaceSamples samples;
};

// The sheet moved by `motion`, as a dense mesh plus oriented samples.
Surface MovedSheet(const Eigen::Isometry3d& motion) {
  Surface s;
  const double half = 0.5 * (kSide - 1) * kStep_m;
  for (int r = 0; r < kSide; ++r) {
    for (int c = 0; c < kSide; ++c)
      s.vertices.push_back(motion * Sheet(c * kStep_m - half, r * kStep_m - half));
  }
  for (int r = 0; r + 1 < kSide; ++r) {
    for (int c = 0; c + 1 < kSide; ++c) {
      const int i = r * kSide + c;
      s.triangles.push_back({i, i + 1, i + kSide});
      s.triangles.push_back({i + 1, i + kSide + 1, i + kSide});
    }
  }
  s.samples.points = s.vertices;
  s.samples.normals = VertexNormals(s.vertices, s.triangles);
  return s;
}

Eigen::Isometry3d MotionAt(int frame) {
  Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
  m.translate(Eigen::Vector3d(0.0006 * frame, 0.0003 * frame, 0.0002 * frame));
  m.translate(Eigen::Vector3d(0, 0, 0.8));
  m.rotate(Eigen::AngleAxisd(0.004 * frame, Eigen::Vector3d::UnitY()));
  m.translate(Eigen::Vector3d(0, 0, -0.8));
  return m;
}

TEST(SequenceTracker, FollowsARigidMotionWithConstantTopologyAndLittleDrift) {
  constexpr int kFrames = 12;
  constexpr double kMaxMedianDrift_m = 0.6e-3;
  SequenceTracker tracker{SequenceTrackerOptions{}};
  TrackedFrame first, last;
  for (int f = 0; f < kFrames; ++f) {
    const Surface s = MovedSheet(MotionAt(f));
    TrackedFrame t = tracker.Track(f, s.vertices, s.triangles, s.samples);
    ASSERT_FALSE(t.vertices.empty());
    if (f == 0) {
      EXPECT_TRUE(t.key_frame);
      first = t;
    } else {
      EXPECT_FALSE(t.key_frame) << "frame " << f << ": " << t.key_frame_reason;
      EXPECT_EQ(t.triangles, first.triangles);
      EXPECT_EQ(t.vertex_ids, first.vertex_ids);
    }
    last = t;
  }
  // Where should each template vertex be? Move its first-frame position by the motion.
  const Eigen::Isometry3d total = MotionAt(kFrames - 1) * MotionAt(0).inverse();
  std::vector<double> errors;
  for (size_t v = 0; v < first.vertices.size(); ++v) {
    const Eigen::Vector3d expected = total * first.vertices[v];
    if (std::abs(expected.x()) > 0.02 || std::abs(expected.y()) > 0.02) continue;  // inner part
    errors.push_back((last.vertices[v] - expected).norm());
  }
  ASSERT_GT(errors.size(), 100u);
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  EXPECT_LT(errors[errors.size() / 2], kMaxMedianDrift_m);
  EXPECT_EQ(tracker.key_frames(), 1);
}

// Exact rays from two cameras 0.8 m away to each n-th template vertex's true position.
std::vector<RayConstraint> TrueRays(const std::vector<Eigen::Vector3d>& first_vertices,
                                    const Eigen::Isometry3d& motion, int stride) {
  std::vector<RayConstraint> rays;
  for (size_t v = 0; v < first_vertices.size(); v += stride) {
    for (const Eigen::Vector3d& camera :
         {Eigen::Vector3d(-0.2, 0, 0), Eigen::Vector3d(0.2, 0, 0)}) {
      RayConstraint ray;
      ray.vertex = static_cast<int>(v);
      ray.origin = camera;
      ray.direction = (motion * first_vertices[v] - camera).normalized();
      rays.push_back(ray);
    }
  }
  return rays;
}

TEST(SequenceTracker, TheTpsPriorMovesTrackedFramesAndKeepsThemOnTheMotion) {
  constexpr int kFrames = 6;
  constexpr double kMaxMedianDrift_m = 0.6e-3;
  for (bool prior : {false, true}) {
    SequenceTrackerOptions options;
    options.tps_prior.enabled = prior;
    SequenceTracker tracker{options};
    TrackedFrame first, last;
    for (int f = 0; f < kFrames; ++f) {
      const Surface s = MovedSheet(MotionAt(f));
      const std::vector<RayConstraint> rays =
          f == 0 ? std::vector<RayConstraint>{}
                 : TrueRays(first.vertices, MotionAt(f) * MotionAt(0).inverse(), 20);
      TrackedFrame t = tracker.Track(f, s.vertices, s.triangles, s.samples, rays);
      ASSERT_FALSE(t.vertices.empty());
      if (f == 0) first = t;
      if (f > 0) {
        EXPECT_FALSE(t.key_frame) << "frame " << f << ": " << t.key_frame_reason;
        EXPECT_EQ(t.tps_prior.applied, prior) << "frame " << f;
        if (prior) {
          EXPECT_GT(t.tps_prior.correspondences, 50) << "frame " << f;
        }
      }
      last = t;
    }
    const Eigen::Isometry3d total = MotionAt(kFrames - 1) * MotionAt(0).inverse();
    std::vector<double> errors;
    for (size_t v = 0; v < first.vertices.size(); ++v) {
      const Eigen::Vector3d expected = total * first.vertices[v];
      if (std::abs(expected.x()) > 0.02 || std::abs(expected.y()) > 0.02) continue;
      errors.push_back((last.vertices[v] - expected).norm());
    }
    ASSERT_GT(errors.size(), 100u);
    std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
    EXPECT_LT(errors[errors.size() / 2], kMaxMedianDrift_m) << "prior " << prior;
  }
}

// A flat sheet sliding within its own plane (which its depth cannot show), with the head
// pose that moves it: the head anchor makes the tracker follow the slide, and its state
// resumes bit for bit.
// A flat sheet (z = 0.8 m) sliding in its own plane, 0.9 mm a frame: a motion its depth
// cannot see; and a head whose pose slides with it (any head centre).
Eigen::Isometry3d Slide(int frame) {
  return Eigen::Isometry3d(Eigen::Translation3d(0.0008 * frame, 0.0004 * frame, 0.0));
}

Surface FlatSheet(int frame) {
  Surface s = MovedSheet(Slide(frame));
  for (auto& v : s.vertices) v.z() = 0.8;
  s.samples.points = s.vertices;
  s.samples.normals = VertexNormals(s.vertices, s.triangles);
  return s;
}

Eigen::Isometry3d SlidingHeadPose(int frame) {
  return Slide(frame) * Eigen::Translation3d(0.01, 0.02, 0.7);
}

HeadMotion SlidingHead(int frame) {
  HeadMotion h;
  h.pose = SlidingHeadPose(frame);
  if (frame > 0) h.motion = *h.pose * SlidingHeadPose(frame - 1).inverse();
  return h;
}

// Median distance of `vertices` from where `motion` takes `start`'s, over the sheet's middle.
double MedianErrorInTheMiddle(const std::vector<Eigen::Vector3d>& start,
                              const std::vector<Eigen::Vector3d>& vertices,
                              const Eigen::Isometry3d& motion) {
  std::vector<double> errors;
  for (size_t v = 0; v < start.size(); ++v) {
    const Eigen::Vector3d expected = motion * start[v];
    if (std::abs(expected.x()) > 0.02 || std::abs(expected.y()) > 0.02) continue;
    errors.push_back((vertices[v] - expected).norm());
  }
  EXPECT_GT(errors.size(), 100u);
  if (errors.empty()) return std::numeric_limits<double>::infinity();
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  return errors[errors.size() / 2];
}

TEST(SequenceTracker, TheHeadAnchorFollowsASlideTheDepthCannotSeeAndResumes) {
  constexpr int kFrames = 8;
  std::vector<double> median_error;
  for (double weight : {0.0, 1.0}) {
    SequenceTrackerOptions options;
    options.head_anchor_weight = weight;
    SequenceTracker tracker{options}, resumed{options};
    TrackedFrame first, last;
    std::string state;
    for (int f = 0; f < kFrames; ++f) {
      const Surface s = FlatSheet(f);
      TrackedFrame t = tracker.Track(f, s.vertices, s.triangles, s.samples, {}, SlidingHead(f));
      ASSERT_FALSE(t.vertices.empty());
      if (f == 0) first = t;
      if (f > 0) {
        EXPECT_EQ(t.fit.anchors > 0, weight > 0) << "frame " << f;
      }
      if (f == 3) {
        internal::StateWriter writer;
        tracker.SaveState(&writer);
        state = writer.bytes();
        internal::StateReader reader(state, "state.bin");
        resumed.LoadState(&reader);
        EXPECT_TRUE(reader.done());
      }
      if (f > 3) {
        EXPECT_EQ(resumed.Track(f, s.vertices, s.triangles, s.samples, {}, SlidingHead(f)).vertices,
                  t.vertices)
            << "frame " << f;
      }
      last = t;
    }
    median_error.push_back(
        MedianErrorInTheMiddle(first.vertices, last.vertices, Slide(kFrames - 1)));
  }
  EXPECT_GT(median_error[0], 3e-3) << "without the anchor the slide (6.3 mm) is not seen";
  EXPECT_LT(median_error[1], 0.6e-3) << "without the anchor " << median_error[0];
}

// The same sliding sheet with head poses that carry noise (0.5 mm and 0.3 deg per frame, as the
// particle filter's exceed the head's): the alpha-beta filter of the anchor's pose makes the
// tracked vertices steadier than the raw poses do, and still follows the slide.
TEST(SequenceTracker, TheHeadAnchorsPoseFilterLowersTheJitterOfNoisyPoses) {
  constexpr int kFrames = 10;
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<Eigen::Isometry3d> poses;
  for (int f = 0; f < kFrames; ++f) {
    Eigen::Isometry3d pose = Slide(f) * Eigen::Translation3d(0.0, 0.0, 0.7);
    const Eigen::Vector3d w(noise(rng), noise(rng), noise(rng));
    pose.linear() = Eigen::AngleAxisd(0.3 * M_PI / 180 * w.norm(), w.normalized()) * pose.linear();
    pose.translation() += 0.0005 * Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    poses.push_back(pose);
  }
  std::vector<double> jitter, error;
  for (double smoothing : {1.0, 0.5}) {
    SequenceTrackerOptions options;
    options.head_anchor_weight = 10;
    options.head_anchor_smoothing = smoothing;
    SequenceTracker tracker{options};
    std::vector<std::vector<Eigen::Vector3d>> frames;
    for (int f = 0; f < kFrames; ++f) {
      const Surface s = FlatSheet(f);
      HeadMotion head;
      head.pose = poses[f];
      frames.push_back(tracker.Track(f, s.vertices, s.triangles, s.samples, {}, head).vertices);
      ASSERT_FALSE(frames.back().empty());
    }
    double sum = 0, err = 0;
    int n = 0, m = 0;
    for (size_t v = 0; v < frames[0].size(); ++v) {
      if (std::abs(frames[0][v].x()) > 0.02 || std::abs(frames[0][v].y()) > 0.02) continue;
      for (int f = 1; f + 1 < kFrames; ++f, ++n) {
        sum += (frames[f + 1][v] - 2 * frames[f][v] + frames[f - 1][v]).norm();
      }
      err += (frames[kFrames - 1][v] - Slide(kFrames - 1) * frames[0][v]).norm();
      ++m;
    }
    jitter.push_back(sum / n);
    error.push_back(err / m);
  }
  EXPECT_LT(jitter[1], 0.7 * jitter[0]) << "raw " << jitter[0] << " m, filtered " << jitter[1];
  EXPECT_LT(error[1], 1.5e-3) << "the slide is 8 mm";
}

TEST(SequenceTracker, AJumpMakesAKeyFrameThatKeepsTopologyAndIdsAndReRegisters) {
  constexpr double kMaxMedianError_m = 1e-3;
  SequenceTracker tracker{SequenceTrackerOptions{}};
  const Surface a = MovedSheet(Eigen::Isometry3d::Identity());
  const TrackedFrame t0 = tracker.Track(0, a.vertices, a.triangles, a.samples);
  // 2.5 cm along the normal and 4 mm sideways: beyond the fit's 1 cm
  // correspondence radius, so every vertex is unmatched.
  const Eigen::Vector3d jump(0.004, 0, 0.025);
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translate(jump);
  const Surface b = MovedSheet(far);
  const TrackedFrame t1 = tracker.Track(1, b.vertices, b.triangles, b.samples);
  EXPECT_TRUE(t1.key_frame);
  EXPECT_NE(t1.key_frame_reason.find("unmatched"), std::string::npos) << t1.key_frame_reason;
  EXPECT_EQ(t1.segment, t0.segment);
  EXPECT_EQ(t1.vertices.size(), t0.vertices.size());
  EXPECT_EQ(t1.triangles, t0.triangles);
  EXPECT_EQ(t1.vertex_ids, t0.vertex_ids);
  std::vector<double> errors;
  for (size_t v = 0; v < t0.vertices.size(); ++v) {
    if (std::abs(t0.vertices[v].x()) > 0.02 || std::abs(t0.vertices[v].y()) > 0.02) continue;
    errors.push_back((t1.vertices[v] - (t0.vertices[v] + jump)).norm());
  }
  ASSERT_GT(errors.size(), 100u);
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  EXPECT_LT(errors[errors.size() / 2], kMaxMedianError_m);
  EXPECT_LT(t1.fit.unmatched_share, 0.1);
  // Tracking goes on from the re-registered template, without another key-frame.
  far.translate(Eigen::Vector3d(0.0005, 0, 0));
  const Surface c = MovedSheet(far);
  const TrackedFrame t2 = tracker.Track(2, c.vertices, c.triangles, c.samples);
  EXPECT_FALSE(t2.key_frame) << t2.key_frame_reason;
  EXPECT_EQ(t2.triangles, t0.triangles);
  EXPECT_EQ(tracker.key_frames(), 2);
}

TEST(SequenceTracker, AGivenTemplateIsRegisteredAtTheFirstFrameWithItsIdsKept) {
  constexpr double kMaxMedianError_m = 1e-3;
  // The template of frame 0, as another run built it; this run starts at frame 6.
  SequenceTracker builder{SequenceTrackerOptions{}};
  const Surface a = MovedSheet(MotionAt(0));
  const TrackedFrame t0 = builder.Track(0, a.vertices, a.triangles, a.samples);
  TemplateMesh given{t0.vertices, t0.triangles, t0.vertex_ids};
  for (int& id : given.vertex_ids) id += 1000;  // ids are the file's, not renumbered

  SequenceTracker tracker{SequenceTrackerOptions{}};
  tracker.StartFrom(given);
  const Surface b = MovedSheet(MotionAt(6));
  const TrackedFrame t6 = tracker.Track(6, b.vertices, b.triangles, b.samples);
  EXPECT_TRUE(t6.key_frame);
  EXPECT_EQ(t6.key_frame_reason, "given template registered");
  EXPECT_EQ(t6.triangles, given.triangles);
  EXPECT_EQ(t6.vertex_ids, given.vertex_ids);
  const Eigen::Isometry3d motion = MotionAt(6) * MotionAt(0).inverse();
  std::vector<double> errors;
  for (size_t v = 0; v < given.vertices.size(); ++v) {
    const Eigen::Vector3d expected = motion * given.vertices[v];
    if (std::abs(expected.x()) > 0.02 || std::abs(expected.y()) > 0.02) continue;
    errors.push_back((t6.vertices[v] - expected).norm());
  }
  ASSERT_GT(errors.size(), 100u);
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  EXPECT_LT(errors[errors.size() / 2], kMaxMedianError_m);
  // Then it tracks as usual, and a template cannot be given any more.
  const Surface c = MovedSheet(MotionAt(7));
  const TrackedFrame t7 = tracker.Track(7, c.vertices, c.triangles, c.samples);
  EXPECT_FALSE(t7.key_frame) << t7.key_frame_reason;
  EXPECT_EQ(tracker.key_frames(), 1);
  EXPECT_THROW(tracker.StartFrom(given), OptionsError);
  SequenceTracker other{SequenceTrackerOptions{}};
  given.vertex_ids.pop_back();
  EXPECT_THROW(other.StartFrom(given), OptionsError);
}

// A chunk of a take starting at frame 6 with the template of frame 0, on the sheet that slides
// in its own plane: registration alone lands where the depth fits (the slide, 5.4 mm by then,
// unseen); with the head pose of the template's frame (the take's head track), the template
// starts where the head took it and the head anchor comes from the template itself.
TEST(SequenceTracker, AGivenTemplateWithItsFramesHeadPoseStartsWhereTheHeadWent) {
  SequenceTracker builder{SequenceTrackerOptions{}};
  const Surface a = FlatSheet(0);
  const TrackedFrame t0 = builder.Track(0, a.vertices, a.triangles, a.samples);
  const TemplateMesh given{t0.vertices, t0.triangles, t0.vertex_ids};
  const Surface b = FlatSheet(6), c = FlatSheet(7);
  std::vector<double> error;
  for (const bool with_pose : {false, true}) {
    SequenceTracker tracker{SequenceTrackerOptions{}};
    tracker.StartFrom(given, with_pose ? std::optional(SlidingHeadPose(0)) : std::nullopt);
    const TrackedFrame t6 =
        tracker.Track(6, b.vertices, b.triangles, b.samples, {}, SlidingHead(6));
    EXPECT_EQ(t6.key_frame_reason, with_pose ? "given template registered from the head pose"
                                             : "given template registered");
    EXPECT_EQ(t6.fit.anchors > 0, with_pose) << "the anchor is there from the registration on";
    EXPECT_EQ(t6.vertex_ids, given.vertex_ids);
    const TrackedFrame t7 =
        tracker.Track(7, c.vertices, c.triangles, c.samples, {}, SlidingHead(7));
    EXPECT_FALSE(t7.key_frame) << t7.key_frame_reason;
    EXPECT_GT(t7.fit.anchors, 0);
    error.push_back(MedianErrorInTheMiddle(given.vertices, t7.vertices, Slide(7)));
  }
  EXPECT_GT(error[0], 3e-3) << "without the pose the slide (6.3 mm at frame 7) is unseen";
  EXPECT_LT(error[1], 0.6e-3) << "without the pose " << error[0] << " m";
}

// The samples of `s` with x < `max_x` only: depth covering part of the template.
Surface Cropped(Surface s, double max_x) {
  SurfaceSamples kept;
  for (size_t i = 0; i < s.samples.points.size(); ++i) {
    if (s.samples.points[i].x() >= max_x) continue;
    kept.points.push_back(s.samples.points[i]);
    kept.normals.push_back(s.samples.normals[i]);
  }
  s.samples = std::move(kept);
  return s;
}

TEST(SequenceTracker, UnmatchedBoundRisesAboveWhatTheLastKeyFrameReached) {
  // From frame 1 on the depth covers x < −4 mm of the 6 cm sheet: with the
  // 1 cm correspondence radius the re-registration at frame 1 leaves ~40 %
  // unmatched, above the 0.35 bound. The next frames track on (bound ~0.5);
  // at frame 4 the depth shrinks to x < −15 mm (~58 % unmatched): a key-frame.
  SequenceTracker tracker{SequenceTrackerOptions{}};
  const Surface full = MovedSheet(MotionAt(0));
  tracker.Track(0, full.vertices, full.triangles, full.samples);
  std::vector<TrackedFrame> frames;
  for (int f = 1; f < 5; ++f) {
    const Surface s = Cropped(MovedSheet(MotionAt(f)), f < 4 ? -0.004 : -0.015);
    frames.push_back(tracker.Track(f, s.vertices, s.triangles, s.samples));
  }
  EXPECT_TRUE(frames[0].key_frame);
  EXPECT_GT(frames[0].fit.unmatched_share, 0.35);
  EXPECT_LT(frames[0].fit.unmatched_share, 0.45);
  for (int i : {1, 2}) {
    EXPECT_FALSE(frames[i].key_frame)
        << "frame " << frames[i].frame << ": " << frames[i].key_frame_reason;
  }
  EXPECT_TRUE(frames[3].key_frame) << "unmatched " << frames[3].fit.unmatched_share;
  EXPECT_NE(frames[3].key_frame_reason.find("unmatched"), std::string::npos)
      << frames[3].key_frame_reason;
}

// The static sheet with a 1.5 mm bump 4 mm wide (finer than the graph's 1 cm
// nodes: only the detail step can follow it) and i.i.d. noise of σ 0.4 mm
// along z on every sample, drawn afresh each frame.
Surface NoisyBumpySheet(std::mt19937* rng) {
  Surface s = MovedSheet(Eigen::Isometry3d::Identity());
  std::normal_distribution<double> noise(0.0, 0.4e-3);
  for (auto& p : s.samples.points) {
    p.z() -=
        1.5e-3 * std::exp(-(p.x() * p.x() + p.y() * p.y()) / (2 * 0.002 * 0.002)) + noise(*rng);
  }
  return s;
}

TEST(SequenceTracker, DetailStepNoiseIsSmoothedOverFramesAndTheDetailStays) {
  constexpr int kFrames = 14;
  // Per smoothing share: the output's mean |second difference| along z over
  // the inner vertices, and its mean z offset within 1.5 mm of the bump centre
  // (last frame).
  auto run = [](double smoothing, bool detail_step, double* jitter_m, double* bump_m) {
    SequenceTrackerOptions options;
    options.detail_smoothing = smoothing;
    options.fit.detail_step = detail_step;
    SequenceTracker tracker{options};
    const Surface clean = MovedSheet(Eigen::Isometry3d::Identity());
    const TrackedFrame t0 = tracker.Track(0, clean.vertices, clean.triangles, clean.samples);
    std::mt19937 rng(7);
    std::vector<TrackedFrame> frames;
    for (int f = 1; f < kFrames; ++f) {
      const Surface s = NoisyBumpySheet(&rng);
      frames.push_back(tracker.Track(f, s.vertices, s.triangles, s.samples));
      ASSERT_FALSE(frames.back().key_frame) << frames.back().key_frame_reason;
    }
    double sum = 0, bump = 0;
    int n = 0, nb = 0;
    for (size_t v = 0; v < t0.vertices.size(); ++v) {
      const Eigen::Vector3d& p = t0.vertices[v];
      if (std::abs(p.x()) > 0.02 || std::abs(p.y()) > 0.02) continue;
      for (size_t i = 1; i + 1 < frames.size(); ++i) {
        sum += std::abs(frames[i + 1].vertices[v].z() - 2 * frames[i].vertices[v].z() +
                        frames[i - 1].vertices[v].z());
        ++n;
      }
      if (p.head<2>().norm() < 0.0015) {
        bump += p.z() - frames.back().vertices[v].z();
        ++nb;
      }
    }
    ASSERT_GT(n, 1000);
    ASSERT_GT(nb, 0);
    *jitter_m = sum / n;
    *bump_m = bump / nb;
  };
  double raw_jitter = 0, raw_bump = 0, smooth_jitter = 0, smooth_bump = 0, graph_jitter = 0,
         graph_bump = 0;
  run(1.0, true, &raw_jitter, &raw_bump);
  run(0.25, true, &smooth_jitter, &smooth_bump);
  run(1.0, false, &graph_jitter, &graph_bump);
  // White noise through d <- d + s(step - d): the second difference shrinks by
  // sqrt(s / (2 - s)) ~ 0.38 at s = 0.25.
  EXPECT_GT(raw_jitter, 0.2e-3);
  EXPECT_LT(smooth_jitter, 0.55 * raw_jitter);
  // The graph alone barely follows the bump; the raw detail step does, and the
  // running offset keeps what it finds (1 - 0.75^13 = 98 % of it).
  EXPECT_LT(graph_bump, 0.25e-3);
  EXPECT_GT(raw_bump, 0.5e-3);
  EXPECT_NEAR(smooth_bump, raw_bump, 0.1e-3);
}

TEST(SequenceTrackerOptions, DetailSmoothingAndTrackedStagesOutsideTheirRangeAreNamed) {
  auto expect_named = [](const SequenceTrackerOptions& options, const std::string& field) {
    try {
      options.Validate();
      ADD_FAILURE() << field << " accepted";
    } catch (const OptionsError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  for (double bad : {0.0, -0.1, 1.5}) {
    SequenceTrackerOptions options;
    options.detail_smoothing = bad;
    expect_named(options, "detail_smoothing");
  }
  for (int bad : {0, 4}) {  // the default fit has 3 stages
    SequenceTrackerOptions options;
    options.tracked_stages = bad;
    expect_named(options, "tracked_stages");
  }
  for (double bad : {-1.0, std::nan("")}) {
    SequenceTrackerOptions options;
    options.head_anchor_weight = bad;
    expect_named(options, "head_anchor_weight");
    options.head_anchor_weight = 1.0;
    options.fit.anchor_loss_m = bad;
    expect_named(options, "anchor_loss_m");
  }
  SequenceTrackerOptions options;
  options.detail_smoothing = 1.0;
  options.tracked_stages = 3;
  options.head_anchor_weight = 0.0;
  options.fit.anchor_loss_m = 0.0;
  EXPECT_NO_THROW(options.Validate());
}

TEST(SequenceTracker, ResumedFromItsStateGivesTheSameFrames) {
  SequenceTracker straight{SequenceTrackerOptions{}};
  SequenceTracker first_half{SequenceTrackerOptions{}};
  std::vector<TrackedFrame> expected;
  std::string state;
  for (int f = 0; f < 5; ++f) {
    const Surface s = MovedSheet(MotionAt(f));
    expected.push_back(straight.Track(f, s.vertices, s.triangles, s.samples));
    if (f < 3) {
      first_half.Track(f, s.vertices, s.triangles, s.samples);
      internal::StateWriter writer;
      first_half.SaveState(&writer);
      state = writer.bytes();
    }
  }
  SequenceTracker resumed{SequenceTrackerOptions{}};
  internal::StateReader reader(state, "state.bin");
  resumed.LoadState(&reader);
  EXPECT_TRUE(reader.done());
  for (int f = 3; f < 5; ++f) {
    const Surface s = MovedSheet(MotionAt(f));
    const TrackedFrame t = resumed.Track(f, s.vertices, s.triangles, s.samples);
    EXPECT_EQ(t.vertices, expected[f].vertices) << "frame " << f;
    EXPECT_EQ(t.vertex_ids, expected[f].vertex_ids);
  }
  const std::string cut = state.substr(0, state.size() / 2);
  internal::StateReader cut_reader(cut, "cut.bin");
  try {
    resumed.LoadState(&cut_reader);
    ADD_FAILURE() << "a truncated state was loaded";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("cut.bin"), std::string::npos) << e.what();
  }
}

TEST(SequenceTracker, FrameWithoutSurfaceIsEmptyAndKeepsTheState) {
  SequenceTracker tracker{SequenceTrackerOptions{}};
  EXPECT_TRUE(tracker.Track(0, {}, {}, SurfaceSamples{}).vertices.empty());
  const Surface a = MovedSheet(Eigen::Isometry3d::Identity());
  EXPECT_TRUE(tracker.Track(1, a.vertices, a.triangles, a.samples).key_frame);
}

// A one-vertex "mesh" for filter tests.
TrackedFrame PointFrame(int frame, const Eigen::Vector3d& p, int segment = 0) {
  TrackedFrame t;
  t.frame = frame;
  t.vertices = {p};
  t.vertex_ids = {0};
  t.segment = segment;
  return t;
}

std::vector<TrackedFrame> RunFilter(const std::vector<TrackedFrame>& input) {
  TrajectoryFilter filter{TrajectoryFilterOptions{}};
  std::vector<TrackedFrame> out;
  for (const auto& f : input) {
    for (auto& r : filter.Push(f)) out.push_back(std::move(r));
  }
  for (auto& r : filter.Flush()) out.push_back(std::move(r));
  return out;
}

TEST(TrajectoryFilter, LinearMotionPassesUnchangedAndEveryFrameComesOutInOrder) {
  std::vector<TrackedFrame> input;
  for (int f = 0; f < 10; ++f) input.push_back(PointFrame(f, Eigen::Vector3d(0.003 * f, 0, 0.8)));
  const auto out = RunFilter(input);
  ASSERT_EQ(out.size(), input.size());
  for (size_t i = 0; i < out.size(); ++i) {
    EXPECT_EQ(out[i].frame, static_cast<int>(i));
    EXPECT_LT((out[i].vertices[0] - input[i].vertices[0]).norm(), 1e-12);
  }
}

TEST(TrajectoryFilter, ReducesJitterOfANoisyPath) {
  constexpr double kNoise_m = 0.0003;
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, kNoise_m);
  std::vector<TrackedFrame> input;
  std::vector<Eigen::Vector3d> truth;
  for (int f = 0; f < 60; ++f) {
    truth.emplace_back(0.002 * f, 0.01 * std::sin(f * 0.1), 0.8);
    input.push_back(
        PointFrame(f, truth.back() + Eigen::Vector3d(noise(rng), noise(rng), noise(rng))));
  }
  const auto out = RunFilter(input);
  double raw = 0, filtered = 0;
  for (int f = 2; f < 58; ++f) {
    raw += (input[f].vertices[0] - truth[f]).norm();
    filtered += (out[f].vertices[0] - truth[f]).norm();
  }
  EXPECT_LT(filtered, 0.7 * raw);
}

// Mean |second difference| over the vertices at frame f, metres.
double JitterAt(const std::vector<TrackedFrame>& frames, int f) {
  double sum = 0;
  const size_t n = frames[f].vertices.size();
  for (size_t v = 0; v < n; ++v)
    sum +=
        (frames[f - 1].vertices[v] - 2 * frames[f].vertices[v] + frames[f + 1].vertices[v]).norm();
  return sum / static_cast<double>(n);
}

TEST(TrajectoryFilter, SmoothsTheEndsOfASequenceAboutAsMuchAsItsMiddle) {
  // 400 points moving along x with white noise: the two frames next to each end
  // get a one-sided window (a local linear fit). Leaving them unfiltered, or
  // shrinking the symmetric window there, left them 7x as jittery as the middle.
  constexpr int kFrames = 20, kPoints = 400;
  constexpr double kNoise_m = 0.0003;
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, kNoise_m);
  std::vector<TrackedFrame> input;
  for (int f = 0; f < kFrames; ++f) {
    TrackedFrame t = PointFrame(f, Eigen::Vector3d::Zero());
    t.vertices.clear();
    t.vertex_ids.clear();
    for (int v = 0; v < kPoints; ++v) {
      t.vertices.push_back(Eigen::Vector3d(0.002 * f, 0.01 * v, 0.8) +
                           Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
      t.vertex_ids.push_back(v);
    }
    input.push_back(std::move(t));
  }
  const auto out = RunFilter(input);
  ASSERT_EQ(out.size(), input.size());
  double middle = 0;
  for (int f = 8; f < 12; ++f) middle += JitterAt(out, f) / 4;
  const double ends = (JitterAt(out, 1) + JitterAt(out, 2) + JitterAt(out, kFrames - 3) +
                       JitterAt(out, kFrames - 2)) /
                      4;
  EXPECT_LT(ends, 3.0 * middle) << "ends " << ends << " m, middle " << middle << " m";
  EXPECT_LT(middle, 0.1 * JitterAt(input, 10));
}

TEST(TrajectoryFilter, FollowsAStepInVelocityWithinItsRadius) {
  // At rest for 20 frames, then 3 mm a frame along x: the window rounds the kink off
  // and is exact again once it no longer spans it (radius 4 frames).
  constexpr int kStep = 20, kRadius = 4;
  constexpr double kSpeed_m = 0.003;
  std::vector<TrackedFrame> input;
  std::vector<double> truth;
  for (int f = 0; f < 40; ++f) {
    truth.push_back(f <= kStep ? 0.0 : kSpeed_m * (f - kStep));
    input.push_back(PointFrame(f, Eigen::Vector3d(truth.back(), 0, 0.8)));
  }
  const auto out = RunFilter(input);
  double worst_m = 0;
  for (int f = 0; f < 40; ++f) {
    const double error_m = std::fabs(out[f].vertices[0].x() - truth[f]);
    if (std::abs(f - kStep) >= kRadius) {
      EXPECT_LT(error_m, 1e-12) << "frame " << f;
    }
    worst_m = std::max(worst_m, error_m);
  }
  EXPECT_LT(worst_m, 0.8 * kSpeed_m);  // the kink is rounded by less than a frame's motion (0.61)
  EXPECT_GT(worst_m, 0.0);             // and it is smoothed, not passed through
}

TEST(TrajectoryFilter, DoesNotMixSegments) {
  std::vector<TrackedFrame> input;
  for (int f = 0; f < 6; ++f) input.push_back(PointFrame(f, Eigen::Vector3d(0, 0, 0.8), 0));
  for (int f = 6; f < 12; ++f) input.push_back(PointFrame(f, Eigen::Vector3d(0.05, 0, 0.8), 1));
  const auto out = RunFilter(input);
  EXPECT_DOUBLE_EQ(out[5].vertices[0].x(), 0.0);
  EXPECT_DOUBLE_EQ(out[6].vertices[0].x(), 0.05);
}

}  // namespace
}  // namespace hair4d
