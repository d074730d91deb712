#include "core/io/timestamps_csv.h"

#include <gtest/gtest.h>

#include <functional>

#include "core/util/error.h"
#include "core/util/file_util.h"
#include "tests/support/temp_dir.h"
#include "tests/support/thrown.h"

namespace hair4d {
namespace {

using testing::TempDir;

using testing::Thrown;

TEST(TimestampsCsv, ParsesHeaderLinesSpacesCrlfAndBlankLines) {
  EXPECT_EQ(ParseTimestampsCsv("frame,time_s\n0,0\n1,0.01\n2,0.02\n", "t.csv"),
            (std::vector<double>{0.0, 0.01, 0.02}));
  EXPECT_EQ(ParseTimestampsCsv(" frame , time_s \r\n\r\n0 , 1.5\r\n1,1.5\r\n2,\t2e0\n\n", "t.csv"),
            (std::vector<double>{1.5, 1.5, 2.0}));
  EXPECT_EQ(ParseTimestampsCsv("frame,time_s\n0,-0.25", "t.csv"), (std::vector<double>{-0.25}));
}
TEST(TimestampsCsv, MalformedLinesNameTheFileAndLine) {
  const auto error = [](const std::string& text) {
    return Thrown<FormatError>([&] { ParseTimestampsCsv(text, "cam0/timestamps.csv"); });
  };
  EXPECT_EQ(error(""),
            "cam0/timestamps.csv: file is empty (expected the header 'frame,time_s', "
            "then one line '<frame>,<time_s>' per frame)");
  EXPECT_EQ(error("frame,time_s\n\n"),
            "cam0/timestamps.csv: no frames after the header 'frame,time_s'");
  EXPECT_EQ(error("frame,time\n0,0\n"),
            "cam0/timestamps.csv:1: expected the header 'frame,time_s', got 'frame,time'");
  EXPECT_EQ(error("0,0.0\n1,0.01\n"),
            "cam0/timestamps.csv:1: expected the header 'frame,time_s', got '0,0.0'");
  EXPECT_EQ(error("frame,time_s\n0,0\n1;0.02\n"),
            "cam0/timestamps.csv:3: expected '<frame>,<time_s>' (two fields), got '1;0.02'");
  EXPECT_EQ(error("frame,time_s\n0,0,7\n"),
            "cam0/timestamps.csv:2: expected '<frame>,<time_s>' (two fields), got '0,0,7'");
  EXPECT_EQ(error("frame,time_s\n0,0\n1.0,0.02\n"),
            "cam0/timestamps.csv:3: frame '1.0' is not an integer");
  EXPECT_EQ(error("frame,time_s\n0,0\n2,0.02\n"),
            "cam0/timestamps.csv:3: frame 2 where frame 1 was expected (one line per frame "
            "file, in order from 0)");
  EXPECT_EQ(error("frame,time_s\n0,0\n1,\n"), "cam0/timestamps.csv:3: time_s '' is not a number");
  EXPECT_EQ(error("frame,time_s\n0,0.0\n1,0.02s\n"),
            "cam0/timestamps.csv:3: time_s '0.02s' is not a number");
  EXPECT_EQ(error("frame,time_s\n0,nan\n"),
            "cam0/timestamps.csv:2: time_s 'nan' is not a finite number of seconds within +-1e9");
  EXPECT_EQ(error("frame,time_s\n0,1e10\n"),
            "cam0/timestamps.csv:2: time_s '1e10' is not a finite number of seconds within +-1e9");
  EXPECT_EQ(error("frame,time_s\n\n0,0.04\n1,0.03\n"),
            "cam0/timestamps.csv:4: time_s 0.03 is before the previous frame's 0.04 (times must "
            "not decrease)");
}

TEST(TimestampsCsv, EqualTimesAreAcceptedAsDuplicatedFrames) {
  EXPECT_EQ(ParseTimestampsCsv("frame,time_s\n0,0.5\n1,0.5\n2,0.5\n", "t.csv"),
            (std::vector<double>{0.5, 0.5, 0.5}));
  EXPECT_EQ(ParseTimestampsCsv("frame,time_s\n0,-1e9\n1,1e9\n", "t.csv"),
            (std::vector<double>{-1e9, 1e9}));
}

TEST(TimestampsCsv, LongOrBinaryFieldsAreShortenedInMessages) {
  const auto error = [](const std::string& text) {
    return Thrown<FormatError>([&] { ParseTimestampsCsv(text, "t.csv"); });
  };
  EXPECT_EQ(error("frame,time_s\n0," + std::string(50, '7') + "x\n"),
            "t.csv:2: time_s '" + std::string(40, '7') + "...' is not a number");
  // Non-printable bytes show as '?'.
  EXPECT_EQ(error(std::string("frame,time_s\n0,0\n1,\x01\xff", 21) + "\n"),
            "t.csv:3: time_s '" + std::string(2, '?') + "' is not a number");
  EXPECT_EQ(error("frame,time_s\nx,0\n"), "t.csv:2: frame 'x' is not an integer");
  EXPECT_EQ(error("frame,time_s\n-1,0\n"),
            "t.csv:2: frame -1 where frame 0 was expected (one line per frame file, in order "
            "from 0)");
}

TEST(TimestampsCsv, ReadsTheFileAndNamesItInMessages) {
  TempDir dir;
  const std::filesystem::path file = dir / "timestamps.csv";
  WriteFileAtomically(file, "frame,time_s\n0,0.000000\n1,0.010000\n2,0.020100\n");
  EXPECT_EQ(ReadTimestampsCsv(file), (std::vector<double>{0.0, 0.01, 0.0201}));

  WriteFileAtomically(file, "frame,time_s\n0,0\n1,abc\n");
  EXPECT_EQ(Thrown<FormatError>([&] { ReadTimestampsCsv(file); }),
            file.string() + ":3: time_s 'abc' is not a number");
  EXPECT_EQ(Thrown<IoError>([&] { ReadTimestampsCsv(dir / "missing.csv"); }),
            (dir / "missing.csv").string() + ": file does not exist");
}

}  // namespace
}  // namespace hair4d
