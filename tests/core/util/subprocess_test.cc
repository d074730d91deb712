#include "core/util/subprocess.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "core/util/error.h"
#include "tests/support/thrown.h"

namespace hair4d {
namespace {

using testing::Thrown;

TEST(RunProcess, CapturesExitCodeAndBothOutputStreamsInOrder) {
  const ProcessResult result =
      RunProcess({"sh", "-c", "echo out; echo err >&2; echo more; exit 3"});
  EXPECT_EQ(result.exit_code, 3);
  EXPECT_EQ(result.output, "out\nerr\nmore\n");
}

TEST(RunProcess, PassesArgumentsWithoutAShell) {
  const ProcessResult result = RunProcess({"printf", "[%s]", "a b", "$HOME", "*"});
  EXPECT_EQ(result.exit_code, 0);
  EXPECT_EQ(result.output, "[a b][$HOME][*]");
}

TEST(RunProcess, WithoutFeedStdinIsEmpty) { EXPECT_EQ(RunProcess({"wc", "-c"}).output, "0\n"); }

TEST(RunProcess, FeedsStdinBeyondThePipeBuffer) {
  const std::string block(1 << 20, 'x');
  const ProcessResult result = RunProcess({"wc", "-c"}, [&](ProcessInput& input) {
    for (int k = 0; k < 3; ++k) ASSERT_TRUE(input.Write(block));
  });
  EXPECT_EQ(result.exit_code, 0);
  EXPECT_EQ(result.output, "3145728\n");
}

TEST(RunProcess, ChildThatExitsWithoutReadingMakesWriteReturnFalse) {
  bool all_written = true;
  const std::string block(1 << 20, 'x');
  // Without SIGPIPE blocked, this process would die on the first write after the exit.
  const ProcessResult result =
      RunProcess({"sh", "-c", "echo bye; exit 4"}, [&](ProcessInput& input) {
        for (int k = 0; k < 64 && all_written; ++k) all_written = input.Write(block);
      });
  EXPECT_FALSE(all_written);
  EXPECT_EQ(result.exit_code, 4);
  EXPECT_EQ(result.output, "bye\n");
}

TEST(RunProcess, FeedThatThrowsKillsTheChildAndRethrows) {
  EXPECT_EQ(Thrown<std::runtime_error>([] {
              RunProcess({"sleep", "600"},
                         [](ProcessInput&) { throw std::runtime_error("producer failed"); });
            }),
            "producer failed");
}

TEST(RunProcess, ChildEndedBySignalReports128PlusSignal) {
  EXPECT_EQ(RunProcess({"sh", "-c", "kill -TERM $$"}).exit_code, 128 + 15);
}

TEST(RunProcess, ProgramThatCannotRunIsIoErrorNamingIt) {
  EXPECT_EQ(Thrown<IoError>([] { RunProcess({"hair4d-no-such-program"}); }),
            "hair4d-no-such-program: cannot run: No such file or directory");
  EXPECT_EQ(Thrown<IoError>([] {
              RunProcess({"/nonexistent/python3", "-c", ""});
            }),
            "/nonexistent/python3: cannot run: No such file or directory");
}

}  // namespace
}  // namespace hair4d
