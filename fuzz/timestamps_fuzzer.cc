// Fuzz target: timestamps.csv parsing and stream synchronisation
// (core/io/timestamps_csv: ParseTimestampsCsv; core/io/stream_sync:
// SynchronizeStreams, DescribeTiming). The first input byte picks the frame rate
// (1..128 Hz), whether the second camera has timestamps (by time) or not (by
// index), and its offset; the rest is the first camera's timestamps.csv. The
// second camera's times are the first's shifted by the offset. Whatever the
// input: only hair4d::Error may be thrown, and a synchronisation that succeeds has
// at least one frame, source frames in range and increasing per camera, and every
// used frame within half a period of the time its views were matched at.
#include <cmath>
#include <string>
#include <vector>

#include "core/io/stream_sync.h"
#include "core/io/timestamps_csv.h"
#include "core/util/error.h"
#include "fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const double rate_hz = 1.0 + (data[0] & 0x7f);
  const bool both_timed = (data[0] & 0x80) != 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  std::vector<double> times;
  try {
    times = hair4d::ParseTimestampsCsv(text, "timestamps.csv");
  } catch (const hair4d::FormatError&) {
    return 0;
  }
  const int frames = static_cast<int>(times.size());
  const double offset_s = (data[0] & 0x0f) * 0.37 / rate_hz;
  hair4d::StreamTimes a{"a",   "a/", hair4d::TimeSource::kTimestampsFile, "a.csv", frames,
                        times, 0.0};
  hair4d::StreamTimes b{"b", "b/", hair4d::TimeSource::kNominal, "none", frames, {}, offset_s};
  if (both_timed) {
    b.source = hair4d::TimeSource::kTimestampsFile;
    b.time_s = times;
  }
  hair4d::CaptureTiming timing;
  try {
    timing = hair4d::SynchronizeStreams({a, b}, rate_hz, "capture");
  } catch (const hair4d::MismatchError&) {
    return 0;
  }
  (void)hair4d::DescribeTiming(timing, rate_hz);
  if (timing.frame_count() < 1) hair4d::fuzz::Fail("no frames but no error");
  const std::vector<const hair4d::StreamTimes*> streams = {&a, &b};
  for (int c = 0; c < 2; ++c) {
    int previous = -1;
    for (int f = 0; f < timing.frame_count(); ++f) {
      const int source = timing.SourceFrame(f, c);
      if (source < 0 || source >= frames || source <= previous) {
        hair4d::fuzz::Fail("source frames out of range or not increasing");
      }
      previous = source;
      if (timing.by_time) {
        const double t = streams[c]->time_s[source] + streams[c]->offset_s;
        const double error_periods = std::abs(t - timing.frame_time_s[f]) * rate_hz;
        // Rounding of times up to 1e9 s costs a few ulps of them.
        const double tolerance =
            1e-6 + 1e-14 * (std::abs(t) + std::abs(timing.frame_time_s[f])) * rate_hz;
        if (!(error_periods <= 0.5 + tolerance)) {
          hair4d::fuzz::Fail("a frame is " + std::to_string(error_periods) +
                             " periods from the time it was matched at");
        }
      }
    }
  }
  return 0;
}
