#include "core/io/image_io.h"

#include <gtest/gtest.h>

#include <functional>
#include <opencv2/core.hpp>

#include "core/util/error.h"
#include "core/util/file_util.h"
#include "tests/support/temp_dir.h"
#include "tests/support/thrown.h"

namespace hair4d {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

using testing::Thrown;

cv::Mat RandomImage(int type, int seed) {
  cv::Mat image(24, 32, type);
  cv::RNG rng(seed);
  rng.fill(image, cv::RNG::UNIFORM, 0, 256);
  return image;
}

TEST(ImageIo, PngRoundTripIsExactForColourAndGray) {
  TempDir dir;
  const cv::Mat colour = RandomImage(CV_8UC3, 1);
  const cv::Mat gray = RandomImage(CV_8UC1, 2);
  WriteImage(dir / "colour.png", colour);
  WriteImage(dir / "gray.png", gray);
  const cv::Mat colour_back = ReadColorImage(dir / "colour.png");
  const cv::Mat gray_back = ReadGrayImage(dir / "gray.png");
  ASSERT_EQ(colour_back.type(), CV_8UC3);
  ASSERT_EQ(gray_back.type(), CV_8UC1);
  EXPECT_EQ(cv::norm(colour_back, colour, cv::NORM_INF), 0);
  EXPECT_EQ(cv::norm(gray_back, gray, cv::NORM_INF), 0);
  // A gray file read as colour, and colour read as gray, keep the size.
  EXPECT_EQ(ReadColorImage(dir / "gray.png").type(), CV_8UC3);
  EXPECT_EQ(ReadGrayImage(dir / "colour.png").size(), colour.size());
  EXPECT_EQ(RemoveTemporaryLeftovers(dir.path()), 0);
}

TEST(ImageIo, MissingFileIsIoError) {
  TempDir dir;
  EXPECT_EQ(Thrown<IoError>([&] { ReadColorImage(dir / "none.png"); }),
            (dir / "none.png").string() + ": file does not exist");
}

TEST(ImageIo, EmptyAndCorruptFilesAreFormatErrors) {
  TempDir dir;
  WriteFileAtomically(dir / "empty.png", "");
  EXPECT_EQ(Thrown<FormatError>([&] { ReadGrayImage(dir / "empty.png"); }),
            (dir / "empty.png").string() + ": file is empty");
  WriteImage(dir / "full.png", RandomImage(CV_8UC3, 3));
  const std::string bytes = ReadFile(dir / "full.png");
  WriteFileAtomically(dir / "cut.png", bytes.substr(0, bytes.size() / 3));
  EXPECT_EQ(Thrown<FormatError>([&] { ReadColorImage(dir / "cut.png"); }),
            (dir / "cut.png").string() + ": cannot decode image (corrupt or truncated)");
}

TEST(ImageIo, UnknownExtensionIsFormatErrorAndWritesNothing) {
  TempDir dir;
  const std::string message =
      Thrown<FormatError>([&] { WriteImage(dir / "a.unknown", RandomImage(CV_8UC3, 4)); });
  EXPECT_EQ(message.rfind((dir / "a.unknown").string() + ": cannot encode image", 0), 0u)
      << message;
  EXPECT_FALSE(fs::exists(dir / "a.unknown"));
}

TEST(ImageIo, WriteIntoFileAsFolderIsIoErrorNamingIt) {
  TempDir dir;
  WriteFileAtomically(dir / "blocker", "x");
  try {
    WriteImage(dir / "blocker" / "a.png", RandomImage(CV_8UC3, 5));
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_EQ(e.subject(), (dir / "blocker").string());
  }
}

}  // namespace
}  // namespace hair4d
