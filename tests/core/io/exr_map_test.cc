#include "core/io/exr_map.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <opencv2/core.hpp>

#include "core/util/error.h"
#include "core/util/file_util.h"
#include "tests/support/full_disk.h"
#include "tests/support/temp_dir.h"

namespace hair4d {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

constexpr double kFloatAttributeTolerance = 1e-6;  // relative, float32 attributes
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

cv::Mat RandomFloats(int rows, int cols, int seed) {
  cv::RNG rng(seed);
  cv::Mat m(rows, cols, CV_32F);
  rng.fill(m, cv::RNG::UNIFORM, 0.3, 1.2);
  return m;
}

ExrHeader SampleHeader() {
  ExrHeader h;
  h.kind = "depth";
  h.camera = "cam2";
  h.frame = 17;
  h.units = "metres";
  h.K << 612.5, 0, 319.5, 0, 611.25, 239.5, 0, 0, 1;
  h.cam_from_world << 0, -1, 0, 0.125, 1, 0, 0, -0.25, 0, 0, 1, 1.5, 0, 0, 0, 1;
  h.depth_min_m = 0.4;
  h.depth_max_m = 1.1;
  h.source_views = {"cam1", "cam3"};
  return h;
}

void ExpectHeadersEqual(const ExrHeader& a, const ExrHeader& b) {
  EXPECT_EQ(a.kind, b.kind);
  EXPECT_EQ(a.camera, b.camera);
  EXPECT_EQ(a.frame, b.frame);
  EXPECT_EQ(a.units, b.units);
  EXPECT_EQ(a.format_version, b.format_version);
  EXPECT_TRUE(a.K.isApprox(b.K, kFloatAttributeTolerance)) << a.K << "\n" << b.K;
  EXPECT_TRUE(a.cam_from_world.isApprox(b.cam_from_world, kFloatAttributeTolerance))
      << a.cam_from_world << "\n"
      << b.cam_from_world;
  EXPECT_NEAR(a.depth_min_m, b.depth_min_m, kFloatAttributeTolerance);
  EXPECT_NEAR(a.depth_max_m, b.depth_max_m, kFloatAttributeTolerance);
  EXPECT_EQ(a.source_views, b.source_views);
}

// Exact float comparison treating NaN == NaN.
void ExpectSameFloats(const cv::Mat& a, const cv::Mat& b) {
  ASSERT_EQ(a.type(), CV_32F);
  ASSERT_EQ(b.type(), CV_32F);
  ASSERT_EQ(a.size(), b.size());
  for (int y = 0; y < a.rows; ++y) {
    for (int x = 0; x < a.cols; ++x) {
      const float va = a.at<float>(y, x), vb = b.at<float>(y, x);
      if (std::isnan(va)) {
        EXPECT_TRUE(std::isnan(vb)) << "at " << x << "," << y;
      } else {
        EXPECT_EQ(va, vb) << "at " << x << "," << y;
      }
    }
  }
}

std::string ThrownMessage(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no exception)";
}

TEST(ExrMap, DepthMapRoundTripKeepsNaNsAndAttributes) {
  TempDir dir;
  DepthMapFile map;
  map.header = SampleHeader();
  map.depth_m = RandomFloats(31, 45, 1);
  map.depth_m.at<float>(0, 0) = kNaN;
  map.depth_m.at<float>(30, 44) = kNaN;
  map.depth_m.row(7).setTo(kNaN);
  map.confidence = RandomFloats(31, 45, 2) / 2.0;
  const fs::path path = dir / "000017.exr";
  WriteDepthMap(path, map);

  const DepthMapFile back = ReadDepthMap(path);
  ExpectHeadersEqual(back.header, map.header);
  ExpectSameFloats(back.depth_m, map.depth_m);
  ExpectSameFloats(back.confidence, map.confidence);
  EXPECT_TRUE(std::isnan(back.depth_m.at<float>(7, 20)));
}

TEST(ExrMap, UnknownDepthRangeStaysNaN) {
  TempDir dir;
  DepthMapFile map;
  map.header.kind = "groundtruth_depth";
  map.depth_m = RandomFloats(4, 5, 3);
  WriteDepthMap(dir / "gt.exr", map);
  const DepthMapFile back = ReadDepthMap(dir / "gt.exr");
  EXPECT_TRUE(std::isnan(back.header.depth_min_m));
  EXPECT_TRUE(std::isnan(back.header.depth_max_m));
  EXPECT_EQ(back.header.kind, "groundtruth_depth");
  EXPECT_EQ(back.header.units, "metres");
  EXPECT_TRUE(back.confidence.empty());
  EXPECT_TRUE(back.header.source_views.empty());
}

TEST(ExrMap, OrientationFieldRoundTrip) {
  TempDir dir;
  OrientationFile field;
  field.header = SampleHeader();
  field.header.kind = "orientation";
  field.re = RandomFloats(20, 12, 4) - 0.75;
  field.im = RandomFloats(20, 12, 5) - 0.75;
  field.confidence = RandomFloats(20, 12, 6);
  WriteOrientationField(dir / "o.exr", field);
  const OrientationFile back = ReadOrientationField(dir / "o.exr");
  ExpectHeadersEqual(back.header, field.header);
  ExpectSameFloats(back.re, field.re);
  ExpectSameFloats(back.im, field.im);
  ExpectSameFloats(back.confidence, field.confidence);
}

TEST(ExrMap, DirectionMapRoundTripKeepsNaNsAndAttributes) {
  TempDir dir;
  DirectionMapFile map;
  map.header = SampleHeader();
  map.header.kind = "direction";
  map.header.units = "unit vector, world frame";
  map.direction = cv::Mat(9, 14, CV_32FC3);
  cv::RNG rng(14);
  for (int y = 0; y < 9; ++y) {
    for (int x = 0; x < 14; ++x) {
      cv::Vec3f t(rng.uniform(-1.f, 1.f), rng.uniform(-1.f, 1.f), rng.uniform(-1.f, 1.f));
      map.direction.at<cv::Vec3f>(y, x) = t / cv::norm(t);
    }
  }
  map.direction.at<cv::Vec3f>(3, 5) = cv::Vec3f(kNaN, kNaN, kNaN);
  const fs::path path = dir / "000017.exr";
  WriteDirectionMap(path, map);

  const DirectionMapFile back = ReadDirectionMap(path);
  ExpectHeadersEqual(back.header, map.header);
  ASSERT_EQ(back.direction.type(), CV_32FC3);
  std::vector<cv::Mat> a, b;
  cv::split(map.direction, a);
  cv::split(back.direction, b);
  for (int c = 0; c < 3; ++c) ExpectSameFloats(b[c], a[c]);
  const ExrImage image = ReadExr(path);
  ASSERT_EQ(image.channels.size(), 3u);
  EXPECT_EQ(image.channels[0].name, "direction.x");
  EXPECT_EQ(image.channels[1].name, "direction.y");
  EXPECT_EQ(image.channels[2].name, "direction.z");
}

TEST(ExrMap, DirectionMapDefaultsKindAndUnits) {
  TempDir dir;
  DirectionMapFile map;
  map.direction = cv::Mat(2, 3, CV_32FC3, cv::Scalar(0, 0, 1));
  WriteDirectionMap(dir / "d.exr", map);
  const DirectionMapFile back = ReadDirectionMap(dir / "d.exr");
  EXPECT_EQ(back.header.kind, "direction");
  EXPECT_EQ(back.header.units, "unit vector, world frame");
}

TEST(ExrMap, DirectionMapMissingOrBadChannelIsFormatErrorNamingFile) {
  TempDir dir;
  ExrImage image;
  image.header.kind = "direction";
  image.channels = {{"direction.x", RandomFloats(4, 4, 15)},
                    {"direction.z", RandomFloats(4, 4, 16)}};
  const fs::path path = dir / "two.exr";
  WriteExr(path, image);
  EXPECT_EQ(ThrownMessage([&] { ReadDirectionMap(path); }),
            path.string() + ": channel 'direction.y' is missing");

  image.channels.push_back({"direction.y", cv::Mat(4, 4, CV_32S, cv::Scalar(1))});
  WriteExr(path, image);
  EXPECT_EQ(ThrownMessage([&] { ReadDirectionMap(path); }),
            path.string() + ": channel 'direction.y' must be float32 (CV_32F)");

  const fs::path depth = dir / "depth.exr";
  DepthMapFile depth_map;
  depth_map.depth_m = RandomFloats(4, 4, 17);
  WriteDepthMap(depth, depth_map);
  EXPECT_EQ(ThrownMessage([&] { ReadDirectionMap(depth); }),
            depth.string() + ": channel 'direction.x' is missing");
}

TEST(ExrMap, WriteDirectionMapRejectsWrongTypeAndEmpty) {
  TempDir dir;
  const fs::path path = dir / "bad.exr";
  DirectionMapFile map;
  EXPECT_EQ(ThrownMessage([&] { WriteDirectionMap(path, map); }),
            path.string() + ": direction map is empty");
  map.direction = RandomFloats(4, 4, 18);
  EXPECT_EQ(ThrownMessage([&] { WriteDirectionMap(path, map); }),
            path.string() + ": direction map must be float32 with 3 channels (CV_32FC3)");
  EXPECT_FALSE(fs::exists(path));
}

TEST(ExrMap, UintIdChannelRoundTripsExactly) {
  TempDir dir;
  ExrImage image;
  image.header.kind = "groundtruth_ids";
  cv::Mat ids(9, 13, CV_32S);
  for (int i = 0; i < static_cast<int>(ids.total()); ++i) ids.at<int>(i) = i * 104729 + 3;
  ids.at<int>(0) = std::numeric_limits<int>::max();
  ids.at<int>(1) = 0;
  image.channels.push_back({"strand_id", ids});
  image.channels.push_back({"Z", RandomFloats(9, 13, 7)});
  WriteExr(dir / "ids.exr", image);

  const ExrImage back = ReadExr(dir / "ids.exr");
  ASSERT_TRUE(back.HasChannel("strand_id"));
  const cv::Mat& read_ids = back.Channel("strand_id", "ids.exr");
  ASSERT_EQ(read_ids.type(), CV_32S);
  EXPECT_EQ(cv::countNonZero(read_ids != ids), 0);
  ExpectSameFloats(back.Channel("Z", "ids.exr"), image.channels[1].values);
}

TEST(ExrMap, NonContinuousInputIsWrittenCorrectly) {
  TempDir dir;
  const cv::Mat big = RandomFloats(20, 20, 8);
  ExrImage image;
  image.header.kind = "test";
  image.channels.push_back({"Z", big(cv::Rect(3, 4, 10, 7))});
  ASSERT_FALSE(image.channels[0].values.isContinuous());
  WriteExr(dir / "roi.exr", image);
  ExpectSameFloats(ReadExr(dir / "roi.exr").Channel("Z", "roi.exr"), big(cv::Rect(3, 4, 10, 7)));
}

TEST(ExrMap, MissingChannelIsFormatErrorNamingFileAndChannel) {
  TempDir dir;
  OrientationFile field;
  field.re = field.im = field.confidence = RandomFloats(4, 4, 9);
  WriteOrientationField(dir / "o.exr", field);
  const fs::path path = dir / "o.exr";
  try {
    ReadDepthMap(path);
    FAIL() << "expected FormatError";
  } catch (const FormatError& e) {
    EXPECT_EQ(std::string(e.what()), path.string() + ": channel 'Z' is missing");
  }
}

TEST(ExrMap, WrongChannelTypeOnReadIsFormatError) {
  TempDir dir;
  ExrImage image;
  image.header.kind = "depth";
  image.channels.push_back({"Z", cv::Mat(4, 4, CV_32S, cv::Scalar(3))});
  const fs::path path = dir / "ids_as_depth.exr";
  WriteExr(path, image);
  EXPECT_EQ(ThrownMessage([&] { ReadDepthMap(path); }),
            path.string() + ": channel 'Z' must be float32 (CV_32F)");
}

TEST(ExrMap, MissingFileIsIoError) {
  TempDir dir;
  const fs::path path = dir / "nothing.exr";
  EXPECT_THROW(ReadExr(path), IoError);
  EXPECT_EQ(ThrownMessage([&] { ReadExr(path); }), path.string() + ": file does not exist");
}

TEST(ExrMap, GarbageFileIsFormatErrorNamingFile) {
  TempDir dir;
  const fs::path path = dir / "garbage.exr";
  WriteFileAtomically(path, std::string(1000, 'x'));
  EXPECT_THROW(ReadExr(path), FormatError);
  EXPECT_EQ(ThrownMessage([&] { ReadExr(path); }).rfind(path.string() + ": ", 0), 0u);
}

TEST(ExrMap, TruncatedFileIsFormatErrorNamingFile) {
  TempDir dir;
  DepthMapFile map;
  map.header.kind = "depth";
  map.depth_m = RandomFloats(64, 64, 10);
  map.confidence = RandomFloats(64, 64, 11);
  const fs::path path = dir / "full.exr";
  WriteDepthMap(path, map);
  const std::string bytes = ReadFile(path);
  for (const double fraction : {0.9, 0.5, 0.1}) {
    const fs::path cut = dir / ("cut.exr");
    WriteFileAtomically(cut, bytes.substr(0, static_cast<size_t>(bytes.size() * fraction)));
    try {
      ReadDepthMap(cut);
      FAIL() << "truncated to " << fraction << " was read without error";
    } catch (const FormatError& e) {
      EXPECT_EQ(std::string(e.what()).rfind(cut.string() + ": ", 0), 0u) << e.what();
    }
  }
}

TEST(ExrMap, NonHair4dExrIsRejected) {
  // A valid EXR without the hair4d version attribute: rename that attribute in
  // the header bytes of a written map.
  TempDir dir;
  ExrImage image;
  image.channels.push_back({"Z", RandomFloats(4, 4, 12)});
  WriteExr(dir / "a.exr", image);
  std::string bytes = ReadFile(dir / "a.exr");
  const std::string key = "hair4d.format_version";
  const size_t at = bytes.find(key);
  ASSERT_NE(at, std::string::npos);
  bytes[at] = 'H';  // a different, unknown attribute name of the same length
  WriteFileAtomically(dir / "b.exr", bytes);
  const std::string message = ThrownMessage([&] { ReadExr(dir / "b.exr"); });
  EXPECT_NE(message.find((dir / "b.exr").string() + ": not a hair4d map"), std::string::npos)
      << message;
}

TEST(ExrMap, NewerFormatVersionIsRejected) {
  TempDir dir;
  ExrImage image;
  image.channels.push_back({"Z", RandomFloats(4, 4, 13)});
  WriteExr(dir / "a.exr", image);
  std::string bytes = ReadFile(dir / "a.exr");
  // The int attribute: name\0 "int"\0 size(4) value(4, little endian).
  const std::string key = std::string("hair4d.format_version") + '\0' + "int" + '\0';
  const size_t at = bytes.find(key);
  ASSERT_NE(at, std::string::npos);
  bytes[at + key.size() + 4] = static_cast<char>(kExrFormatVersion + 1);
  WriteFileAtomically(dir / "b.exr", bytes);
  const std::string message = ThrownMessage([&] { ReadExr(dir / "b.exr"); });
  EXPECT_NE(
      message.find("format version " + std::to_string(kExrFormatVersion + 1) + " is not supported"),
      std::string::npos)
      << message;
}

TEST(ExrMap, WriteRejectsBadChannelsWithMessages) {
  TempDir dir;
  const fs::path path = dir / "bad.exr";
  const std::string p = path.string() + ": ";
  ExrImage image;
  EXPECT_EQ(ThrownMessage([&] { WriteExr(path, image); }), p + "no channels to write");

  image.channels = {{"Z", RandomFloats(4, 4, 1)}, {"confidence", RandomFloats(5, 4, 2)}};
  EXPECT_EQ(ThrownMessage([&] { WriteExr(path, image); }),
            p + "channel 'confidence' is 4x5, channel 'Z' is 4x4; all channels must have the "
                "same size");

  image.channels = {{"Z", RandomFloats(4, 4, 1)}, {"Z", RandomFloats(4, 4, 2)}};
  EXPECT_EQ(ThrownMessage([&] { WriteExr(path, image); }), p + "duplicate channel 'Z'");

  image.channels = {{"Z", cv::Mat(4, 4, CV_64F, cv::Scalar(1))}};
  EXPECT_EQ(ThrownMessage([&] { WriteExr(path, image); }),
            p + "channel 'Z' must be CV_32F or CV_32S with one channel");

  image.channels = {{"id", cv::Mat(4, 4, CV_32S, cv::Scalar(-1))}};
  EXPECT_EQ(ThrownMessage([&] { WriteExr(path, image); }),
            p + "id channel 'id' has negative values (stored as uint32)");

  image.channels = {{"Z", cv::Mat()}};
  EXPECT_EQ(ThrownMessage([&] { WriteExr(path, image); }), p + "channel 'Z' is empty");

  DepthMapFile map;
  map.depth_m = RandomFloats(4, 4, 1);
  map.confidence = RandomFloats(3, 4, 1);
  EXPECT_EQ(ThrownMessage([&] { WriteDepthMap(path, map); }),
            p + "channel 'confidence' is 4x3, expected 4x4");
  EXPECT_FALSE(fs::exists(path));
}

TEST(ExrMap, WriteIntoFileAsFolderIsIoErrorAndLeavesNoTemporary) {
  TempDir dir;
  WriteFileAtomically(dir / "file", "x");
  DepthMapFile map;
  map.depth_m = RandomFloats(4, 4, 1);
  EXPECT_THROW(WriteDepthMap(dir / "file" / "d.exr", map), IoError);
  EXPECT_EQ(RemoveTemporaryLeftovers(dir.path()), 0);
}

TEST(ExrMap, FullDiskIsIoErrorNamingFileAndKeepsOldFile) {
  TempDir dir;
  testing::FullDisk disk(dir / "disk", 64 * 1024);
  if (!disk.mounted()) GTEST_SKIP() << disk.reason();
  const fs::path path = disk.path() / "000000.exr";
  DepthMapFile map;
  map.depth_m = RandomFloats(8, 8, 1);
  WriteDepthMap(path, map);
  const std::string before = ReadFile(path);
  // Random floats hardly compress: about 500 kB, more than the disk holds.
  map.depth_m = RandomFloats(300, 400, 2);
  try {
    WriteDepthMap(path, map);
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_EQ(e.subject(), path.string());
  }
  EXPECT_EQ(ReadFile(path), before);
  EXPECT_EQ(RemoveTemporaryLeftovers(disk.path()), 0);
}

TEST(ExrMap, OverwriteReplacesAndLeavesNoTemporary) {
  TempDir dir;
  DepthMapFile map;
  map.depth_m = RandomFloats(4, 4, 1);
  WriteDepthMap(dir / "d.exr", map);
  map.depth_m = RandomFloats(6, 6, 2);
  WriteDepthMap(dir / "d.exr", map);
  EXPECT_EQ(ReadDepthMap(dir / "d.exr").depth_m.rows, 6);
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir.path())) {
    (void)entry;
    ++files;
  }
  EXPECT_EQ(files, 1);
}

}  // namespace
}  // namespace hair4d
