#include "core/io/stream_sync.h"

#include <gtest/gtest.h>

#include <functional>
#include <limits>

#include "core/util/error.h"
#include "tests/support/thrown.h"

namespace hair4d {
namespace {

using testing::Thrown;

// Times that are exact to well below a nanosecond.
constexpr double kTimeTolerance_s = 1e-12;

// Camera `camera`'s stream with timestamps `times_s` from "<camera>.csv".
StreamTimes Timed(const std::string& camera, const std::vector<double>& times_s,
                  double offset_s = 0.0) {
  return {camera,
          camera + "/",
          TimeSource::kTimestampsFile,
          camera + ".csv",
          static_cast<int>(times_s.size()),
          times_s,
          offset_s};
}

// Camera `camera`'s stream of `frames` frames without timestamps.
StreamTimes Untimed(const std::string& camera, int frames, double offset_s = 0.0) {
  return {camera, camera + "/", TimeSource::kNominal, "none", frames, {}, offset_s};
}

// k / rate_hz for k = 0..frames-1.
std::vector<double> Uniform(int frames, double rate_hz) {
  std::vector<double> times;
  for (int k = 0; k < frames; ++k) times.push_back(k / rate_hz);
  return times;
}

std::vector<int> SourceFramesOf(const CaptureTiming& timing, int camera) {
  std::vector<int> frames;
  for (int f = 0; f < timing.frame_count(); ++f) frames.push_back(timing.SourceFrame(f, camera));
  return frames;
}

TEST(SynchronizeStreams, JitterWithinHalfAPeriodKeepsEveryFrameAndNearestWins) {
  const double rate_hz = 100.0;
  StreamTimes a{"a",     "a/", TimeSource::kTimestampsFile,
                "a.csv", 5,    {0.0, 0.0103, 0.0198, 0.0304, 0.0399},
                0.0};
  // b's frames 1 and 2 are both nearest to 0.01 s (2 is nearer), so b has no
  // frame at 0.02 s; its frame 3 jitters but stays within half a period of 0.03 s.
  StreamTimes b{"b",     "b/", TimeSource::kTimestampsFile,
                "b.csv", 5,    {0.0, 0.0055, 0.0110, 0.0320, 0.0401},
                0.0};
  const CaptureTiming t = SynchronizeStreams({a, b}, rate_hz, "capture");
  ASSERT_EQ(t.frame_count(), 4);
  const std::vector<int> expected_a = {0, 1, 3, 4}, expected_b = {0, 2, 3, 4};
  for (int f = 0; f < 4; ++f) {
    EXPECT_EQ(t.SourceFrame(f, 0), expected_a[f]) << f;
    EXPECT_EQ(t.SourceFrame(f, 1), expected_b[f]) << f;
  }
  ASSERT_EQ(t.skipped.size(), 1u);
  EXPECT_NEAR(t.skipped[0].time_s, 0.02, 1e-12);
  EXPECT_EQ(t.streams[1].used_frames, 4);
  EXPECT_TRUE(t.streams[0].dropped.empty());
  EXPECT_TRUE(t.streams[0].duplicated.empty());
}
TEST(SynchronizeStreams, ByIndexWithoutTimestampsKeepsFrameIndices) {
  StreamTimes a{"a", "a/", TimeSource::kNominal, "none", 3, {}, 0.0};
  StreamTimes b{"b", "b/", TimeSource::kNominal, "none", 3, {}, 0.3};  // offset of 0.3 s
  const CaptureTiming t = SynchronizeStreams({a, b}, 10.0, "capture");
  EXPECT_FALSE(t.by_time);
  ASSERT_EQ(t.frame_count(), 3);
  for (int f = 0; f < 3; ++f) EXPECT_EQ(t.SourceFrame(f, 1), f);
  EXPECT_NEAR(t.streams[1].first_time_s, 0.3, 1e-12);
  EXPECT_NEAR(t.streams[1].last_time_s, 0.5, 1e-12);
}

TEST(SynchronizeStreams, DroppedFramesAreCountedFromTheGapAndSkippedInEveryView) {
  const double rate_hz = 100.0;
  // b loses the frames of 0.02 and 0.03 s: a gap of 3 periods, 2 frames dropped.
  const CaptureTiming t = SynchronizeStreams(
      {Timed("a", Uniform(7, rate_hz)), Timed("b", {0.0, 0.01, 0.04, 0.05, 0.06})}, rate_hz,
      "capture");
  ASSERT_TRUE(t.by_time);
  EXPECT_EQ(t.camera_count, 2);
  EXPECT_EQ(SourceFramesOf(t, 0), (std::vector<int>{0, 1, 4, 5, 6}));
  EXPECT_EQ(SourceFramesOf(t, 1), (std::vector<int>{0, 1, 2, 3, 4}));
  const std::vector<double> expected_times_s = {0.0, 0.01, 0.04, 0.05, 0.06};
  ASSERT_EQ(t.frame_time_s.size(), expected_times_s.size());
  for (size_t f = 0; f < expected_times_s.size(); ++f) {
    EXPECT_NEAR(t.frame_time_s[f], expected_times_s[f], kTimeTolerance_s) << f;
  }
  EXPECT_NEAR(t.start_s, 0.0, kTimeTolerance_s);
  EXPECT_NEAR(t.end_s, 0.06, kTimeTolerance_s);

  const StreamTiming& b = t.streams[1];
  ASSERT_EQ(b.dropped.size(), 1u);
  EXPECT_EQ(b.dropped[0].after_frame, 1);
  EXPECT_NEAR(b.dropped[0].time_s, 0.01, kTimeTolerance_s);
  EXPECT_EQ(b.dropped[0].count, 2);
  EXPECT_EQ(b.DroppedCount(), 2);
  EXPECT_TRUE(b.duplicated.empty());
  EXPECT_EQ(b.used_frames, 5);
  EXPECT_EQ(b.first_used_frame, 0);
  EXPECT_EQ(b.last_used_frame, 4);
  const StreamTiming& a = t.streams[0];
  EXPECT_TRUE(a.dropped.empty());
  EXPECT_EQ(a.frame_count, 7);
  EXPECT_EQ(a.used_frames, 5);
  EXPECT_EQ(a.last_used_frame, 6);

  ASSERT_EQ(t.skipped.size(), 2u);
  EXPECT_NEAR(t.skipped[0].time_s, 0.02, kTimeTolerance_s);
  EXPECT_NEAR(t.skipped[1].time_s, 0.03, kTimeTolerance_s);
  EXPECT_EQ(t.skipped[0].missing_cameras, std::vector<std::string>{"b"});
  EXPECT_EQ(t.skipped[1].missing_cameras, std::vector<std::string>{"b"});
}

TEST(SynchronizeStreams, FrameLessThanHalfAPeriodAfterTheLastIsADuplicate) {
  const double rate_hz = 100.0;
  // a's frame 2 comes 0.4 periods after frame 1.
  const CaptureTiming t = SynchronizeStreams(
      {Timed("a", {0.0, 0.01, 0.014, 0.02, 0.03}), Timed("b", Uniform(4, rate_hz))}, rate_hz,
      "capture");
  EXPECT_EQ(SourceFramesOf(t, 0), (std::vector<int>{0, 1, 3, 4}));
  EXPECT_EQ(SourceFramesOf(t, 1), (std::vector<int>{0, 1, 2, 3}));
  const StreamTiming& a = t.streams[0];
  ASSERT_EQ(a.duplicated.size(), 1u);
  EXPECT_EQ(a.duplicated[0].frame, 2);
  EXPECT_NEAR(a.duplicated[0].time_s, 0.014, kTimeTolerance_s);
  EXPECT_TRUE(a.dropped.empty());
  EXPECT_EQ(a.used_frames, 4);
  EXPECT_TRUE(t.skipped.empty());
}

TEST(SynchronizeStreams, OffsetsMoveStreamsOntoTheRigClockAndCutThemToTheCommonSpan) {
  const double rate_hz = 100.0;
  // b's clock starts 2 periods later on the rig clock: a 0.00..0.05 s, b 0.02..0.07 s.
  const CaptureTiming t = SynchronizeStreams(
      {Timed("a", Uniform(6, rate_hz)), Timed("b", Uniform(6, rate_hz), 0.02)}, rate_hz, "capture");
  EXPECT_EQ(SourceFramesOf(t, 0), (std::vector<int>{2, 3, 4, 5}));
  EXPECT_EQ(SourceFramesOf(t, 1), (std::vector<int>{0, 1, 2, 3}));
  EXPECT_NEAR(t.start_s, 0.02, kTimeTolerance_s);
  EXPECT_NEAR(t.end_s, 0.05, kTimeTolerance_s);
  EXPECT_NEAR(t.frame_time_s.front(), 0.02, kTimeTolerance_s);
  EXPECT_NEAR(t.streams[1].first_time_s, 0.02, kTimeTolerance_s);
  EXPECT_NEAR(t.streams[1].last_time_s, 0.07, kTimeTolerance_s);
  EXPECT_DOUBLE_EQ(t.streams[1].offset_s, 0.02);
  EXPECT_EQ(t.streams[0].first_used_frame, 2);
  EXPECT_EQ(t.streams[0].last_used_frame, 5);
  EXPECT_TRUE(t.skipped.empty());
}

TEST(SynchronizeStreams, StreamsThatTouchWithinHalfAPeriodShareOneFrame) {
  const double rate_hz = 100.0;
  // a ends at 0.02 s, b starts 0.4 periods later.
  const CaptureTiming t = SynchronizeStreams(
      {Timed("a", Uniform(3, rate_hz)), Timed("b", {0.024, 0.034, 0.044})}, rate_hz, "capture");
  ASSERT_EQ(t.frame_count(), 1);
  EXPECT_EQ(t.SourceFrame(0, 0), 2);
  EXPECT_EQ(t.SourceFrame(0, 1), 0);
  EXPECT_NEAR(t.frame_time_s[0], 0.024, kTimeTolerance_s);
}

TEST(SynchronizeStreams, ByIndexRequiresEqualFrameCounts) {
  EXPECT_EQ(Thrown<MismatchError>([] {
              SynchronizeStreams({Untimed("a", 3), Untimed("b", 2)}, 10.0, "capture");
            }),
            "capture: unsynchronized streams: frame counts differ (b: 2, a: 3)");
}

TEST(SynchronizeStreams, ByIndexRefusesDroppedOrDuplicatedFramesOfTimedStreams) {
  const double rate_hz = 100.0;
  EXPECT_EQ(Thrown<MismatchError>([&] {
              SynchronizeStreams({Timed("a", {0.0, 0.01, 0.03, 0.04}), Untimed("b", 4)}, rate_hz,
                                 "capture");
            }),
            "a/: camera 'a': its times (a.csv) show 1 dropped frame after frame 1 (at 0.010 s); "
            "frames cannot be matched by time because camera 'b' has no timestamps (give every "
            "camera timestamps: <camera>/timestamps.csv or a video, see docs/FORMATS.md)");
  EXPECT_EQ(Thrown<MismatchError>([&] {
              SynchronizeStreams(
                  {Timed("a", {0.0, 0.01, 0.01, 0.02}), Untimed("b", 4), Untimed("c", 4)}, rate_hz,
                  "capture");
            }),
            "a/: camera 'a': its times (a.csv) show a duplicated frame 2 (at 0.010 s); frames "
            "cannot be matched by time because cameras 'b' and 'c' have no timestamps (give "
            "every camera timestamps: <camera>/timestamps.csv or a video, see docs/FORMATS.md)");
  // Without drops or duplicates, a timed stream is matched by index like the others.
  const CaptureTiming t =
      SynchronizeStreams({Timed("a", Uniform(4, rate_hz)), Untimed("b", 4)}, rate_hz, "capture");
  EXPECT_FALSE(t.by_time);
  EXPECT_EQ(SourceFramesOf(t, 0), (std::vector<int>{0, 1, 2, 3}));
}

TEST(SynchronizeStreams, BadArgumentsAndStreamsNameTheReason) {
  const auto error = [](const std::vector<StreamTimes>& streams, double rate_hz) {
    return Thrown<MismatchError>([&] { SynchronizeStreams(streams, rate_hz, "capture"); });
  };
  EXPECT_EQ(error({}, 100.0), "capture: no streams");
  EXPECT_EQ(error({Untimed("a", 2)}, 0.0), "capture: frame rate must be > 0 (got 0)");
  EXPECT_EQ(error({Untimed("a", 2)}, -5.0), "capture: frame rate must be > 0 (got -5)");
  EXPECT_EQ(error({Untimed("a", 2)}, std::numeric_limits<double>::quiet_NaN()),
            "capture: frame rate must be > 0 (got nan)");
  EXPECT_EQ(error({Untimed("a", 0)}, 100.0), "a/: camera 'a': the stream has no frames");
  StreamTimes short_times = Timed("a", {0.0, 0.01});
  short_times.frame_count = 3;
  EXPECT_EQ(error({short_times}, 100.0), "a/: camera 'a': 2 times for 3 frames");
  EXPECT_EQ(error({Timed("a", {0.0, std::numeric_limits<double>::infinity()})}, 100.0),
            "a/: camera 'a': frame 1: time is not finite or out of range (|time| > 2e9 s)");
  // The offset counts: 1e9 s + 1.5e9 s is beyond 2e9 s.
  EXPECT_EQ(error({Timed("a", {1e9}, 1.5e9)}, 100.0),
            "a/: camera 'a': frame 0: time is not finite or out of range (|time| > 2e9 s)");
  EXPECT_EQ(error({Timed("a", {0.0, 0.02, 0.01})}, 100.0),
            "a/: camera 'a': frame 2: time goes backwards (0.010 s after 0.020 s)");
}

TEST(SynchronizeStreams, TimesInOtherUnitsThanSecondsAreRefused) {
  // Milliseconds at 50 Hz: the median step is 1000 periods.
  EXPECT_EQ(Thrown<MismatchError>([] {
              SynchronizeStreams({Timed("a", {0, 20, 40, 60})}, 50.0, "capture");
            }),
            "a/: camera 'a': its times step by 20.000 s (median, a.csv), but rig.json's "
            "frame_rate_hz 50 means 0.020 s per frame; are the times in seconds and the rate "
            "right?");
  // Within 25% of the period is accepted.
  EXPECT_NO_THROW(SynchronizeStreams({Timed("a", {0, 0.024, 0.048, 0.072})}, 50.0, "capture"));
  // Three frames are too few for the check: the steps count as dropped frames.
  const CaptureTiming t = SynchronizeStreams({Timed("a", {0, 20, 40})}, 50.0, "capture");
  EXPECT_EQ(t.frame_count(), 3);
  EXPECT_EQ(t.streams[0].DroppedCount(), 2 * 999);
}

TEST(SynchronizeStreams, StreamsWithoutACommonTimeAreRefused) {
  const double rate_hz = 100.0;
  EXPECT_EQ(Thrown<MismatchError>([&] {
              SynchronizeStreams(
                  {Timed("a", Uniform(3, rate_hz)), Timed("b", Uniform(3, rate_hz), 1.0)}, rate_hz,
                  "capture");
            }),
            "capture: unsynchronized streams: no common time span (a 0.000..0.020 s, b "
            "1.000..1.020 s; times from the timestamps plus rig.json time_offset_s)");
  // A common span, but a and b never have a frame at the same time.
  EXPECT_EQ(
      Thrown<MismatchError>([&] {
        SynchronizeStreams({Timed("a", {0.0, 0.02}), Timed("b", {0.01, 0.03})}, rate_hz, "capture");
      }),
      "capture: unsynchronized streams: in the common time span 0.010..0.020 s there is "
      "no time at which every camera has a frame");
  // More periods than integer slot numbers can count exactly.
  EXPECT_EQ(
      Thrown<MismatchError>([] {
        SynchronizeStreams({Timed("a", {0.0, 1.5e9}), Timed("b", {0.0, 1.5e9})}, 1e6, "capture");
      }),
      "capture: unsynchronized streams: the common time span 0.0000000..1500000000.0000000 s "
      "is too long");
}

TEST(StreamTiming, DroppedCountSumsAndSaturates) {
  StreamTiming timing;
  EXPECT_EQ(timing.DroppedCount(), 0);
  timing.dropped = {{1, 0.01, 3}, {5, 0.09, 4}};
  EXPECT_EQ(timing.DroppedCount(), 7);
  timing.dropped.push_back({9, 0.2, 1000000000000LL});
  EXPECT_EQ(timing.DroppedCount(), std::numeric_limits<int>::max());
}

TEST(DescribeTiming, ByTimeListsSourcesSpansDropsAndSkippedTimes) {
  const double rate_hz = 100.0;
  const CaptureTiming t = SynchronizeStreams(
      {Timed("a", Uniform(7, rate_hz)), Timed("b", {0.0, 0.01, 0.04, 0.05, 0.06})}, rate_hz,
      "capture");
  EXPECT_EQ(DescribeTiming(t, rate_hz),
            "  a times: a.csv; 7 frames, 0.000..0.060 s, offset +0.000 s; 0 dropped, 0 "
            "duplicated; used 5 of 7 (frames 0..6)\n"
            "  b times: b.csv; 5 frames, 0.000..0.060 s, offset +0.000 s; 2 dropped (2 frames "
            "after frame 1 at 0.010 s), 0 duplicated; used 5 of 5 (frames 0..4)\n"
            "  synchronised by time: common span 0.000..0.060 s, 5 frames used, 2 times skipped "
            "because a camera has no frame there (0.020 s: no frame from b; 0.030 s: no frame "
            "from b)\n");
}

TEST(DescribeTiming, ByIndexNamesTheCamerasWithoutTimestamps) {
  const double rate_hz = 10.0;
  const CaptureTiming t = SynchronizeStreams(
      {Timed("a", Uniform(3, rate_hz)), Untimed("b", 3, -0.25)}, rate_hz, "capture");
  EXPECT_EQ(DescribeTiming(t, rate_hz),
            "  a times: a.csv; 3 frames, 0.000..0.200 s, offset +0.000 s; 0 dropped, 0 "
            "duplicated; used 3 of 3 (frames 0..2)\n"
            "  b times: none; 3 frames, -0.250..-0.050 s, offset -0.250 s; used 3 of 3 (frames "
            "0..2)\n"
            "  synchronised by frame index (b has no timestamps): 3 frames used, time = frame / "
            "10 fps + offset\n");
  const CaptureTiming untimed =
      SynchronizeStreams({Untimed("a", 1), Untimed("b", 1)}, rate_hz, "capture");
  EXPECT_NE(DescribeTiming(untimed, rate_hz)
                .find("  synchronised by frame index (no timestamps): 1 frame used"),
            std::string::npos)
      << DescribeTiming(untimed, rate_hz);
}

TEST(DescribeTiming, ListsAtMostFiveEntriesOfEachKind) {
  const double rate_hz = 100.0;
  // Frames 1, 3, ..., 11 repeat the previous frame's time: six duplicates.
  const std::vector<double> times_s = {0.0,  0.0,  0.01, 0.01, 0.02, 0.02, 0.03, 0.03,
                                       0.04, 0.04, 0.05, 0.05, 0.06, 0.07, 0.08};
  const CaptureTiming t = SynchronizeStreams({Timed("a", times_s)}, rate_hz, "capture");
  EXPECT_EQ(t.streams[0].duplicated.size(), 6u);
  EXPECT_EQ(DescribeTiming(t, rate_hz),
            "  a times: a.csv; 15 frames, 0.000..0.080 s, offset +0.000 s; 0 dropped, 6 "
            "duplicated (skipped: frame 1 at 0.000 s; frame 3 at 0.010 s; frame 5 at 0.020 s; "
            "frame 7 at 0.030 s; frame 9 at 0.040 s; ...); used 9 of 15 (frames 0..14)\n"
            "  synchronised by time: common span 0.000..0.080 s, 9 frames used, no time "
            "skipped\n");
}

TEST(ChooseVideoTimes, UsesUniformPresentationTimesAsTheyAre) {
  const std::vector<double> pts = {0.0, 0.02, 0.04, 0.06};
  const VideoTimes v = ChooseVideoTimes(pts, 50.0, 50.0, "cam0.mp4");
  EXPECT_EQ(v.source, TimeSource::kVideoPresentation);
  EXPECT_EQ(v.source_text, "presentation times of cam0.mp4");
  EXPECT_EQ(v.time_s, pts);
  EXPECT_TRUE(v.uniform);
}

TEST(ChooseVideoTimes, RescalesAFileThatPlaysAtAnotherRate) {
  // Recorded at 100 Hz, played back at 25 fps: steps of 0.04 s are 0.01 s of the rig.
  const std::vector<double> pts = {0.0, 0.04, 0.08, 0.12};
  const VideoTimes v = ChooseVideoTimes(pts, 25.0, 100.0, "cam0.mp4");
  EXPECT_EQ(v.source, TimeSource::kVideoPresentation);
  EXPECT_EQ(v.source_text,
            "presentation times of cam0.mp4 scaled by 25/100 (the file plays at 25 fps)");
  ASSERT_EQ(v.time_s.size(), pts.size());
  for (size_t i = 0; i < pts.size(); ++i) EXPECT_NEAR(v.time_s[i], 0.01 * i, kTimeTolerance_s);
  // Without the file's rate the times are kept (and later refused as off the rig's rate).
  const VideoTimes unknown_rate = ChooseVideoTimes(pts, 0.0, 100.0, "cam0.mp4");
  EXPECT_EQ(unknown_rate.source_text, "presentation times of cam0.mp4");
  EXPECT_EQ(unknown_rate.time_s, pts);
}

TEST(ChooseVideoTimes, ADroppedFrameMakesTheTimesNonUniform) {
  const VideoTimes v = ChooseVideoTimes({0.0, 0.02, 0.06, 0.08}, 50.0, 50.0, "cam0.mp4");
  EXPECT_EQ(v.source, TimeSource::kVideoPresentation);
  EXPECT_FALSE(v.uniform);
}

TEST(ChooseVideoTimes, UnusableTimesMeanNoTimestamps) {
  for (const std::vector<double>& pts : std::vector<std::vector<double>>{{}, {0.0}}) {
    const VideoTimes v = ChooseVideoTimes(pts, 50.0, 50.0, "cam0.mp4");
    EXPECT_EQ(v.source, TimeSource::kNominal);
    EXPECT_EQ(v.source_text, "none (a single frame)");
    EXPECT_TRUE(v.time_s.empty());
    EXPECT_TRUE(v.uniform);
  }
  const std::vector<std::vector<double>> unusable = {
      {0.0, 0.04, 0.02},                                     // backwards
      {0.1, 0.1, 0.1},                                       // no progress
      {-0.02, 0.0, 0.02},                                    // negative
      {0.0, std::numeric_limits<double>::quiet_NaN(), 0.04}  // not a number
  };
  for (const std::vector<double>& pts : unusable) {
    const VideoTimes v = ChooseVideoTimes(pts, 50.0, 50.0, "cam0.mp4");
    EXPECT_EQ(v.source, TimeSource::kNominal);
    EXPECT_EQ(v.source_text, "none (cam0.mp4 has no usable presentation times)");
    EXPECT_TRUE(v.time_s.empty());
  }
}

}  // namespace
}  // namespace hair4d
