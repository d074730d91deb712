// The frame loop: finished frames are skipped, processed ones recorded in the journal,
// progress follows every frame, a stop request ends the loop between frames.
#include "pipeline/sequence_runner.h"

#include <gtest/gtest.h>

#include "core/util/error.h"
#include "core/util/file_util.h"
#include "tests/support/temp_dir.h"

namespace hair4d {
namespace {

TEST(RunFrameLoop, SkipsFinishedFramesAndRecordsTheOthers) {
  testing::TempDir dir;
  RunJournal journal(dir.path(), "test", {{"k", 1}});
  std::vector<int> processed, progress;
  FrameLoop loop;
  loop.finished = [](int f) { return f == 3; };
  loop.process = [&](int f) -> std::optional<nlohmann::json> {
    processed.push_back(f);
    if (f == 4) return std::nullopt;  // nothing to record
    return nlohmann::json{{"seconds", {{"work", 0.5}}}};
  };
  RunCallbacks callbacks;
  callbacks.progress = [&](int done, int total, int frame) {
    EXPECT_EQ(total, 4);
    EXPECT_EQ(done, static_cast<int>(progress.size()) + 1);
    progress.push_back(frame);
  };
  const FrameLoopSummary s = RunFrameLoop(FrameRange{2, 6}, loop, &journal, callbacks);
  EXPECT_EQ(processed, (std::vector<int>{2, 4, 5}));
  EXPECT_EQ(progress, (std::vector<int>{2, 3, 4, 5}));
  EXPECT_EQ(s.frames, 4);
  EXPECT_EQ(s.processed, 3);
  EXPECT_EQ(s.skipped, 1);
  EXPECT_FALSE(s.stopped);
  const nlohmann::json saved = nlohmann::json::parse(ReadFile(dir.path() / "run.json"));
  EXPECT_TRUE(saved["frames"].contains("2"));
  EXPECT_FALSE(saved["frames"].contains("4"));
  EXPECT_DOUBLE_EQ(saved["seconds_total"]["work"].get<double>(), 1.0);
}

TEST(RunFrameLoop, StopsBetweenFramesAndSavesTheJournal) {
  testing::TempDir dir;
  RunJournal journal(dir.path(), "test", {{"k", 1}});
  int calls = 0;
  FrameLoop loop;
  loop.process = [&](int) -> std::optional<nlohmann::json> {
    ++calls;
    return nlohmann::json::object();
  };
  RunCallbacks callbacks;
  callbacks.stop = [&] { return calls == 2; };
  const FrameLoopSummary s = RunFrameLoop(FrameRange{0, 10}, loop, &journal, callbacks);
  EXPECT_TRUE(s.stopped);
  EXPECT_EQ(s.processed, 2);
  const nlohmann::json saved = nlohmann::json::parse(ReadFile(dir.path() / "run.json"));
  EXPECT_EQ(saved["frames"].size(), 2u);
  // A second run with the same options resumes; other options are refused.
  EXPECT_NO_THROW(RunJournal(dir.path(), "test", {{"k", 1}}));
  EXPECT_THROW(RunJournal(dir.path(), "test", {{"k", 2}}), OptionsError);
}

TEST(RunJournal, ThreadCountIsRecordedButDoesNotBlockAResume) {
  testing::TempDir dir;
  {
    RunJournal journal(dir.path(), "test", {{"k", 1}, {"threads", 2}});
    journal.Save();
  }
  EXPECT_NO_THROW(RunJournal(dir.path(), "test", {{"k", 1}, {"threads", 1}}));
}

}  // namespace
}  // namespace hair4d
