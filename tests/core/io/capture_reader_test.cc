#include "core/io/capture_reader.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <functional>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/io/rig_json.h"
#include "core/util/error.h"
#include "core/util/file_util.h"
#include "tests/support/temp_dir.h"
#include "tests/support/thrown.h"

namespace hair4d {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

constexpr int kWidth = 64;
constexpr int kHeight = 48;
// Mean absolute difference per channel between a written and a decoded video
// frame; lossy codecs on flat frames stay well below this, while consecutive
// test frames differ by 25 levels.
constexpr double kMaxVideoError = 8.0;

Rig MakeRig(int cameras) {
  Rig rig;
  rig.frame_rate_hz = 50.0;
  for (int c = 0; c < cameras; ++c) {
    Camera cam = LookAtCamera("cam" + std::to_string(c), kWidth, kHeight, 60.0,
                              Eigen::Vector3d(0.3 * c, 0, -1), Eigen::Vector3d(0, 0, 0),
                              Eigen::Vector3d(0, -1, 0));
    cam.time_offset_s = 0.001 * c;
    rig.cameras.push_back(cam);
  }
  return rig;
}

// Frame `frame` of camera `camera`: flat colour, distinct per frame and camera,
// with a small square so that PNG content is not trivially uniform.
cv::Mat TestImage(int camera, int frame, cv::Size size = {kWidth, kHeight}) {
  const int v = 30 + 25 * frame + 10 * camera;
  cv::Mat image(size, CV_8UC3, cv::Scalar(v % 256, (v / 2) % 256, 255 - v % 256));
  cv::rectangle(image, cv::Rect(4 + frame, 4, 8, 8), cv::Scalar(255, 255, 255), cv::FILLED);
  return image;
}

cv::Mat TestMask(int frame) {
  cv::Mat mask(kHeight, kWidth, CV_8U, cv::Scalar(0));
  cv::rectangle(mask, cv::Rect(10, 10 + frame, 20, 10), cv::Scalar(7), cv::FILLED);
  return mask;
}

class Capture {
 public:
  explicit Capture(int cameras) : rig_(MakeRig(cameras)) { WriteRigJson(rig_, dir_ / "rig.json"); }
  void SetTimeOffsets(const std::vector<double>& offsets_s) {
    for (size_t c = 0; c < offsets_s.size(); ++c) rig_.cameras[c].time_offset_s = offsets_s[c];
    WriteRigJson(rig_, dir_ / "rig.json");
  }
  // <camera>/timestamps.csv with one line per time.
  fs::path WriteTimestamps(int camera, const std::vector<double>& times_s) {
    std::ostringstream text;
    text << "frame,time_s\n";
    text.precision(17);
    for (size_t k = 0; k < times_s.size(); ++k) text << k << "," << times_s[k] << "\n";
    const fs::path file = dir_ / rig_.cameras[camera].name / "timestamps.csv";
    WriteFileAtomically(file, text.str());
    return file;
  }
  const fs::path& path() const { return dir_.path(); }
  fs::path operator/(const std::string& name) const { return dir_ / name; }
  const Rig& rig() const { return rig_; }

  void WriteFolder(int camera, int frames, const std::string& extension = ".png") {
    const fs::path folder = dir_ / rig_.cameras[camera].name;
    fs::create_directories(folder);
    for (int k = 0; k < frames; ++k) {
      ASSERT_TRUE(
          cv::imwrite((folder / FrameFileName(k, extension)).string(), TestImage(camera, k)));
    }
  }
  void WriteMasks(int camera, int frames) {
    const fs::path folder = dir_ / "masks" / rig_.cameras[camera].name;
    fs::create_directories(folder);
    for (int k = 0; k < frames; ++k) {
      ASSERT_TRUE(cv::imwrite((folder / FrameFileName(k, ".png")).string(), TestMask(k)));
    }
  }
  fs::path WriteVideo(int camera, int frames, const std::string& extension, const char* fourcc) {
    const fs::path file = dir_ / (rig_.cameras[camera].name + extension);
    cv::VideoWriter writer(file.string(),
                           cv::VideoWriter::fourcc(fourcc[0], fourcc[1], fourcc[2], fourcc[3]),
                           rig_.frame_rate_hz, cv::Size(kWidth, kHeight));
    EXPECT_TRUE(writer.isOpened()) << file;
    for (int k = 0; k < frames; ++k) writer.write(TestImage(camera, k));
    writer.release();
    return file;
  }

 private:
  TempDir dir_;
  Rig rig_;
};

using testing::Thrown;

double MeanAbsDifference(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat difference;
  cv::absdiff(a, b, difference);
  const cv::Scalar m = cv::mean(difference);
  return (m[0] + m[1] + m[2]) / 3.0;
}

bool SameImage(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

TEST(CaptureReader, ImageFoldersWithMasksRoundTrip) {
  Capture capture(2);
  capture.WriteFolder(0, 5);
  capture.WriteFolder(1, 5);
  capture.WriteMasks(0, 5);
  capture.WriteMasks(1, 5);
  CaptureReader reader = CaptureReader::Open(capture.path());
  EXPECT_EQ(reader.frame_count(), 5);
  EXPECT_TRUE(reader.has_masks());
  EXPECT_EQ(reader.rig().cameras.size(), 2u);
  EXPECT_EQ(reader.stream_kind(1), StreamKind::kImageFolder);
  EXPECT_EQ(reader.stream_path(1), capture / "cam1");
  for (const int k : {0, 3, 1, 4, 2}) {
    const FrameSet set = reader.Read(k);
    EXPECT_EQ(set.frame, k);
    ASSERT_EQ(set.images.size(), 2u);
    ASSERT_EQ(set.masks.size(), 2u);
    ASSERT_EQ(set.time_s.size(), 2u);
    for (int c = 0; c < 2; ++c) {
      EXPECT_TRUE(SameImage(set.images[c], TestImage(c, k))) << "camera " << c << " frame " << k;
      ASSERT_EQ(set.masks[c].type(), CV_8U);
      EXPECT_TRUE(SameImage(set.masks[c], TestMask(k) != 0));
      EXPECT_DOUBLE_EQ(set.time_s[c], k / 50.0 + 0.001 * c);
    }
  }
  const std::string description = reader.Describe();
  EXPECT_NE(description.find("2 cameras, 5 frames at 50 fps"), std::string::npos) << description;
  EXPECT_NE(description.find("masks: yes"), std::string::npos) << description;
  EXPECT_NE(description.find("cam1: 64x48, image folder cam1/ (png)"), std::string::npos)
      << description;
  EXPECT_NE(description.find("  cam1 times: none (no cam1/timestamps.csv); 5 frames, "
                             "0.001..0.081 s, offset +0.001 s; used 5 of 5 (frames 0..4)\n"),
            std::string::npos)
      << description;
  EXPECT_NE(description.find("  synchronised by frame index (no timestamps): 5 frames used"),
            std::string::npos)
      << description;
  EXPECT_FALSE(reader.timing().by_time);
}

TEST(CaptureReader, JpegFramesWithoutMasks) {
  Capture capture(1);
  capture.WriteFolder(0, 3, ".jpg");
  CaptureReader reader = CaptureReader::Open(capture.path());
  EXPECT_EQ(reader.frame_count(), 3);
  EXPECT_FALSE(reader.has_masks());
  const FrameSet set = reader.Read(2);
  EXPECT_TRUE(set.masks.empty());
  EXPECT_LT(MeanAbsDifference(set.images[0], TestImage(0, 2)), kMaxVideoError);
}

TEST(CaptureReader, MissingRigIsIoError) {
  TempDir dir;
  EXPECT_EQ(Thrown<IoError>([&] { CaptureReader::Open(dir.path()); }),
            (dir / "rig.json").string() + ": file does not exist");
  EXPECT_EQ(Thrown<IoError>([&] { CaptureReader::Open(dir / "nowhere"); }),
            (dir / "nowhere").string() + ": capture folder does not exist");
}

TEST(CaptureReader, CorruptPngNamesTheFile) {
  Capture capture(2);
  capture.WriteFolder(0, 4);
  capture.WriteFolder(1, 4);
  const fs::path bad = capture / "cam1" / "000002.png";
  const std::string bytes = ReadFile(bad);
  WriteFileAtomically(bad, bytes.substr(0, bytes.size() / 2));
  CaptureReader reader = CaptureReader::Open(capture.path());
  reader.Read(1);
  EXPECT_EQ(Thrown<FormatError>([&] { reader.Read(2); }),
            bad.string() + ": cannot decode image (corrupt or truncated)");
  reader.Read(3);  // the reader stays usable

  // A corrupt first frame is found on open.
  const fs::path first = capture / "cam0" / "000000.png";
  WriteFileAtomically(first, "not a png");
  EXPECT_EQ(Thrown<FormatError>([&] { CaptureReader::Open(capture.path()); }),
            first.string() + ": cannot decode image (corrupt or truncated)");
}

TEST(CaptureReader, WrongFrameSizeNamesFileAndSizes) {
  Capture capture(1);
  capture.WriteFolder(0, 3);
  const fs::path middle = capture / "cam0" / "000001.png";
  cv::imwrite(middle.string(), TestImage(0, 1, cv::Size(32, 24)));
  CaptureReader reader = CaptureReader::Open(capture.path());
  EXPECT_EQ(Thrown<MismatchError>([&] { reader.Read(1); }),
            middle.string() + ": image is 32x24, expected 64x48 (rig.json, camera 'cam0')");

  const fs::path first = capture / "cam0" / "000000.png";
  cv::imwrite(first.string(), TestImage(0, 0, cv::Size(66, 48)));
  EXPECT_EQ(Thrown<MismatchError>([&] { CaptureReader::Open(capture.path()); }),
            first.string() + ": image is 66x48, expected 64x48 (rig.json, camera 'cam0')");
}

TEST(CaptureReader, DifferentLengthsAreUnsynchronizedStreams) {
  Capture capture(3);
  capture.WriteFolder(0, 5);
  capture.WriteFolder(1, 4);
  capture.WriteVideo(2, 5, ".avi", "MJPG");
  EXPECT_EQ(Thrown<MismatchError>([&] { CaptureReader::Open(capture.path()); }),
            capture.path().string() +
                ": unsynchronized streams: frame counts differ (cam0: 5 frames in cam0/, cam1: "
                "4 frames in cam1/, cam2: 5 frames in cam2.avi)");
}

// Stream discovery (stream_discovery_test.cc) reports these; Open passes them on.
TEST(CaptureReader, StreamAndMaskErrorsReachOpenUnchanged) {
  Capture capture(2);
  capture.WriteFolder(0, 3);
  const std::string message = Thrown<IoError>([&] { CaptureReader::Open(capture.path()); });
  EXPECT_EQ(message.rfind((capture / "cam1").string() + ": no stream for camera 'cam1'", 0), 0u)
      << message;
  capture.WriteFolder(1, 3);
  fs::remove(capture / "cam1" / "000001.png");
  EXPECT_EQ(Thrown<IoError>([&] { CaptureReader::Open(capture.path()); }),
            (capture / "cam1" / "000001.png").string() +
                ": frame 1 is missing (camera 'cam1' has frames up to 000002.png)");
  capture.WriteFolder(1, 3);
  capture.WriteMasks(0, 3);
  EXPECT_EQ(Thrown<IoError>([&] { CaptureReader::Open(capture.path()); }),
            (capture / "masks" / "cam1").string() +
                ": no masks for camera 'cam1' (masks/ exists, so every camera needs masks)");
  capture.WriteMasks(1, 2);
  EXPECT_EQ(
      Thrown<MismatchError>([&] { CaptureReader::Open(capture.path()); }),
      (capture / "masks" / "cam1").string() + ": 2 mask frames, but camera 'cam1' has 3 frames");
}

TEST(CaptureReader, FrameOutOfRangeIsOptionsError) {
  Capture capture(1);
  capture.WriteFolder(0, 2);
  CaptureReader reader = CaptureReader::Open(capture.path());
  EXPECT_EQ(Thrown<OptionsError>([&] { reader.Read(2); }),
            capture.path().string() + ": frame 2 is out of range (the capture has 2 frames, 0..1)");
  EXPECT_THROW(reader.Read(-1), OptionsError);
}

struct VideoCase {
  const char* extension;
  const char* fourcc;
};

class CaptureReaderVideo : public ::testing::TestWithParam<VideoCase> {};

TEST_P(CaptureReaderVideo, FrameCountAndContentSequentialAndSeeking) {
  constexpr int kFrames = 8;
  Capture capture(2);
  capture.WriteVideo(0, kFrames, GetParam().extension, GetParam().fourcc);
  capture.WriteFolder(1, kFrames);
  CaptureReader reader = CaptureReader::Open(capture.path());
  EXPECT_EQ(reader.frame_count(), kFrames);
  EXPECT_EQ(reader.stream_kind(0), StreamKind::kVideo);
  EXPECT_EQ(reader.stream_path(0), capture / (std::string("cam0") + GetParam().extension));
  // Sequential, then backwards and forwards jumps.
  for (const int k : {0, 1, 2, 3, 4, 5, 6, 7, 2, 6, 0, 7, 1}) {
    const FrameSet set = reader.Read(k);
    ASSERT_EQ(set.images[0].type(), CV_8UC3);
    ASSERT_EQ(set.images[0].size(), cv::Size(kWidth, kHeight));
    EXPECT_LT(MeanAbsDifference(set.images[0], TestImage(0, k)), kMaxVideoError) << "frame " << k;
    EXPECT_TRUE(SameImage(set.images[1], TestImage(1, k)));
  }
  const std::string description = reader.Describe();
  EXPECT_NE(description.find(std::string("cam0: 64x48, video cam0") + GetParam().extension),
            std::string::npos)
      << description;
}

INSTANTIATE_TEST_SUITE_P(Codecs, CaptureReaderVideo,
                         ::testing::Values(VideoCase{".avi", "MJPG"}, VideoCase{".mp4", "mp4v"}),
                         [](const ::testing::TestParamInfo<VideoCase>& info) {
                           return std::string(info.param.extension + 1);
                         });

TEST(CaptureReader, TruncatedVideoNamesCameraAndFrame) {
  constexpr int kFrames = 20;
  Capture capture(1);
  const fs::path video = capture.WriteVideo(0, kFrames, ".avi", "MJPG");
  const std::string bytes = ReadFile(video);
  // Cut in the frame data: the header still announces 20 frames, decoding stops early.
  WriteFileAtomically(video, bytes.substr(0, bytes.size() * 9 / 10));
  const std::string message = Thrown<FormatError>([&] { CaptureReader::Open(capture.path()); });
  EXPECT_EQ(message.rfind(video.string() + ": frame ", 0), 0u) << message;
  EXPECT_NE(message.find(": cannot decode (camera 'cam0': the file announces 20 frames"),
            std::string::npos)
      << message;
  // Cut so deep that the container cannot be opened: still names file and camera.
  WriteFileAtomically(video, bytes.substr(0, 300));
  EXPECT_EQ(Thrown<FormatError>([&] { CaptureReader::Open(capture.path()); }),
            video.string() +
                ": cannot open video of camera 'cam0' (not a video FFmpeg can "
                "decode, or truncated)");
}

TEST(CaptureReader, VideoOfWrongSizeNamesVideo) {
  Capture capture(1);
  const fs::path file = capture / "cam0.avi";
  cv::VideoWriter writer(file.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 50,
                         cv::Size(32, 24));
  ASSERT_TRUE(writer.isOpened());
  for (int k = 0; k < 3; ++k) writer.write(TestImage(0, k, cv::Size(32, 24)));
  writer.release();
  EXPECT_EQ(Thrown<MismatchError>([&] { CaptureReader::Open(capture.path()); }),
            file.string() + ": frame 0: image is 32x24, expected 64x48 (rig.json, camera 'cam0')");
}

TEST(CaptureReader, GarbageVideoIsFormatError) {
  Capture capture(1);
  WriteFileAtomically(capture / "cam0.mp4", std::string(5000, 'z'));
  const std::string message = Thrown<FormatError>([&] { CaptureReader::Open(capture.path()); });
  EXPECT_EQ(message.rfind((capture / "cam0.mp4").string() + ": ", 0), 0u) << message;
}

// ---- timestamps and synchronisation ------------------------------------------
// The CSV format and the matching rules are tested directly in timestamps_csv_test.cc
// and stream_sync_test.cc; these tests go through whole captures.

constexpr double kPeriod_s = 1.0 / 50.0;  // MakeRig's frame rate

std::vector<double> Uniform(int frames) {
  std::vector<double> times;
  for (int k = 0; k < frames; ++k) times.push_back(k * kPeriod_s);
  return times;
}

std::vector<int> SourceFramesOf(const CaptureReader& reader, int camera) {
  std::vector<int> frames;
  for (int f = 0; f < reader.frame_count(); ++f) {
    frames.push_back(reader.timing().SourceFrame(f, camera));
  }
  return frames;
}

TEST(CaptureReader, MalformedTimestampsFileIsRefusedOnOpen) {
  Capture capture(2);
  capture.WriteFolder(0, 3);
  capture.WriteFolder(1, 3);
  capture.WriteTimestamps(0, Uniform(3));
  const fs::path file = capture / "cam1" / "timestamps.csv";
  WriteFileAtomically(file, "frame,time_s\n0,0\n1,abc\n2,0.04\n");
  EXPECT_EQ(Thrown<FormatError>([&] { CaptureReader::Open(capture.path()); }),
            file.string() + ":3: time_s 'abc' is not a number");
  // One line per frame file.
  capture.WriteTimestamps(1, Uniform(2));
  EXPECT_EQ(Thrown<MismatchError>([&] { CaptureReader::Open(capture.path()); }),
            file.string() +
                ": 2 frame times for 3 frames in cam1/ (000000.png..000002.png); "
                "give one line per frame file");
}

TEST(CaptureReader, DroppedFrameIsSkippedInAllViewsAndReported) {
  Capture capture(2);  // offsets 0 and 1 ms
  capture.WriteFolder(0, 6);
  capture.WriteFolder(1, 5);
  capture.WriteMasks(0, 6);
  capture.WriteMasks(1, 5);
  capture.WriteTimestamps(0, Uniform(6));
  // cam1 loses the frame at 0.06 s: its frame 3 is at 0.08 s.
  capture.WriteTimestamps(1, {0.0, 0.02, 0.04, 0.08, 0.10});
  CaptureReader reader = CaptureReader::Open(capture.path());
  ASSERT_TRUE(reader.timing().by_time);
  EXPECT_EQ(reader.frame_count(), 5);
  EXPECT_EQ(SourceFramesOf(reader, 0), (std::vector<int>{0, 1, 2, 4, 5}));
  EXPECT_EQ(SourceFramesOf(reader, 1), (std::vector<int>{0, 1, 2, 3, 4}));
  const StreamTiming& cam1 = reader.timing().streams[1];
  ASSERT_EQ(cam1.dropped.size(), 1u);
  EXPECT_EQ(cam1.dropped[0].after_frame, 2);
  EXPECT_EQ(cam1.dropped[0].count, 1);
  EXPECT_EQ(cam1.DroppedCount(), 1);
  EXPECT_TRUE(reader.timing().streams[0].dropped.empty());
  ASSERT_EQ(reader.timing().skipped.size(), 1u);
  EXPECT_NEAR(reader.timing().skipped[0].time_s, 0.061, 1e-12);
  EXPECT_EQ(reader.timing().skipped[0].missing_cameras, std::vector<std::string>{"cam1"});

  // Output frame 3 pairs the two images of 0.08 s, with their masks.
  const FrameSet set = reader.Read(3);
  EXPECT_EQ(set.source_frames, (std::vector<int>{4, 3}));
  EXPECT_TRUE(SameImage(set.images[0], TestImage(0, 4)));
  EXPECT_TRUE(SameImage(set.images[1], TestImage(1, 3)));
  EXPECT_TRUE(SameImage(set.masks[0], TestMask(4) != 0));
  EXPECT_TRUE(SameImage(set.masks[1], TestMask(3) != 0));
  EXPECT_NEAR(set.time_s[0], 0.08, 1e-12);
  EXPECT_NEAR(set.time_s[1], 0.081, 1e-12);
  EXPECT_NEAR(set.sync_time_s, 0.081, 1e-12);
}

TEST(CaptureReader, DuplicatedFrameIsSkippedAndReported) {
  Capture capture(2);
  capture.WriteFolder(0, 5);
  capture.WriteFolder(1, 4);
  // cam0 delivers the frame of 0.02 s twice (frames 1 and 2).
  capture.WriteTimestamps(0, {0.0, 0.02, 0.02, 0.04, 0.06});
  capture.WriteTimestamps(1, Uniform(4));
  CaptureReader reader = CaptureReader::Open(capture.path());
  EXPECT_EQ(reader.frame_count(), 4);
  EXPECT_EQ(SourceFramesOf(reader, 0), (std::vector<int>{0, 1, 3, 4}));
  EXPECT_EQ(SourceFramesOf(reader, 1), (std::vector<int>{0, 1, 2, 3}));
  const StreamTiming& cam0 = reader.timing().streams[0];
  ASSERT_EQ(cam0.duplicated.size(), 1u);
  EXPECT_EQ(cam0.duplicated[0].frame, 2);
  EXPECT_TRUE(cam0.dropped.empty());
  EXPECT_TRUE(reader.timing().skipped.empty());
  EXPECT_TRUE(SameImage(reader.Read(2).images[0], TestImage(0, 3)));
  EXPECT_NE(reader.Describe().find("0 dropped, 1 duplicated (skipped: frame 2 at 0.020 s); "
                                   "used 4 of 5 (frames 0..4)"),
            std::string::npos)
      << reader.Describe();
}

TEST(CaptureReader, OffsetsCutStreamsToTheirCommonSpan) {
  Capture capture(2);
  // cam1's clock starts 2 frames (40 ms) later on the rig clock.
  capture.SetTimeOffsets({0.0, 0.04});
  capture.WriteFolder(0, 6);
  capture.WriteFolder(1, 6);
  capture.WriteTimestamps(0, Uniform(6));  // 0.00 .. 0.10 s
  capture.WriteTimestamps(1, Uniform(6));  // 0.04 .. 0.14 s
  CaptureReader reader = CaptureReader::Open(capture.path());
  EXPECT_EQ(reader.frame_count(), 4);
  EXPECT_EQ(SourceFramesOf(reader, 0), (std::vector<int>{2, 3, 4, 5}));
  EXPECT_EQ(SourceFramesOf(reader, 1), (std::vector<int>{0, 1, 2, 3}));
  EXPECT_NEAR(reader.timing().start_s, 0.04, 1e-12);
  EXPECT_NEAR(reader.timing().end_s, 0.10, 1e-12);
  const FrameSet set = reader.Read(0);
  EXPECT_TRUE(SameImage(set.images[0], TestImage(0, 2)));
  EXPECT_TRUE(SameImage(set.images[1], TestImage(1, 0)));
  EXPECT_NEAR(set.time_s[0], set.time_s[1], 1e-12);
  EXPECT_THROW(reader.Read(4), OptionsError);

  // No overlap at all: refused, naming every camera's span.
  capture.SetTimeOffsets({0.0, 1.0});
  EXPECT_EQ(Thrown<MismatchError>([&] { CaptureReader::Open(capture.path()); }),
            capture.path().string() +
                ": unsynchronized streams: no common time span (cam0 0.000..0.100 s, cam1 "
                "1.000..1.100 s; times from the timestamps plus rig.json time_offset_s)");
}

TEST(CaptureReader, SummaryNamesSourcesSpansDropsAndFramesUsed) {
  Capture capture(2);  // offsets 0 and 1 ms
  capture.WriteFolder(0, 6);
  capture.WriteFolder(1, 5);
  capture.WriteTimestamps(0, {0.0, 0.02, 0.04, 0.06, 0.06, 0.08});
  capture.WriteTimestamps(1, {0.0, 0.02, 0.06, 0.08, 0.10});
  CaptureReader reader = CaptureReader::Open(capture.path());
  const std::string expected =
      "capture " + capture.path().string() +
      ": 2 cameras, 4 frames at 50 fps (0.08 s), masks: no\n"
      "  cam0: 64x48, image folder cam0/ (png)\n"
      "  cam1: 64x48, image folder cam1/ (png)\n"
      "  cam0 times: cam0/timestamps.csv; 6 frames, 0.000..0.080 s, offset +0.000 s; 0 dropped, "
      "1 duplicated (skipped: frame 4 at 0.060 s); used 4 of 6 (frames 0..5)\n"
      "  cam1 times: cam1/timestamps.csv; 5 frames, 0.001..0.101 s, offset +0.001 s; 1 dropped "
      "(1 frame after frame 1 at 0.021 s), 0 duplicated; used 4 of 5 (frames 0..3)\n"
      "  synchronised by time: common span 0.001..0.080 s, 4 frames used, 1 time skipped "
      "because a camera has no frame there (0.041 s: no frame from cam1)\n";
  EXPECT_EQ(reader.Describe(), expected);
}

TEST(CaptureReader, TimestampsOfSomeCamerasOnlyMatchByIndexAndRefuseDrops) {
  Capture capture(2);
  capture.WriteFolder(0, 4);
  capture.WriteFolder(1, 4);
  capture.WriteTimestamps(0, Uniform(4));
  CaptureReader reader = CaptureReader::Open(capture.path());
  EXPECT_FALSE(reader.timing().by_time);
  EXPECT_EQ(reader.frame_count(), 4);
  EXPECT_NE(reader.Describe().find("  synchronised by frame index (cam1 has no timestamps): 4 "
                                   "frames used"),
            std::string::npos)
      << reader.Describe();

  capture.WriteTimestamps(0, {0.0, 0.02, 0.06, 0.08});
  EXPECT_EQ(Thrown<MismatchError>([&] { CaptureReader::Open(capture.path()); }),
            (capture / "cam0").string() +
                ": camera 'cam0': its times (cam0/timestamps.csv) show 1 dropped frame after "
                "frame 1 (at 0.020 s); frames cannot be matched by time because camera 'cam1' "
                "has no timestamps (give every camera timestamps: <camera>/timestamps.csv or a "
                "video, see docs/FORMATS.md)");
}

TEST(CaptureReader, TimestampsInOtherUnitsThanSecondsAreRefused) {
  Capture capture(2);
  capture.WriteFolder(0, 5);
  capture.WriteFolder(1, 5);
  capture.WriteTimestamps(0, Uniform(5));
  capture.WriteTimestamps(1, {0, 20, 40, 60, 80});  // milliseconds
  EXPECT_EQ(Thrown<MismatchError>([&] { CaptureReader::Open(capture.path()); }),
            (capture / "cam1").string() +
                ": camera 'cam1': its times step by 20.000 s (median, cam1/timestamps.csv), but "
                "rig.json's frame_rate_hz 50 means 0.020 s per frame; are the times in seconds "
                "and the rate right?");
}

TEST(CaptureReader, VideosOfDifferentLengthsAreCutToTheCommonSpan) {
  Capture capture(2);  // offsets 0 and 1 ms
  capture.WriteVideo(0, 7, ".mp4", "mp4v");
  capture.WriteVideo(1, 5, ".mp4", "mp4v");
  CaptureReader reader = CaptureReader::Open(capture.path());
  ASSERT_TRUE(reader.timing().by_time);
  EXPECT_EQ(reader.frame_count(), 5);
  EXPECT_EQ(reader.timing().streams[0].source, TimeSource::kVideoPresentation);
  EXPECT_EQ(SourceFramesOf(reader, 0), (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_NE(reader.Describe().find("  cam0 times: presentation times of cam0.mp4; 7 frames, "
                                   "0.000..0.120 s, offset +0.000 s; 0 dropped, 0 duplicated; "
                                   "used 5 of 7 (frames 0..4)"),
            std::string::npos)
      << reader.Describe();
  for (int k = 4; k >= 0; --k) {
    EXPECT_LT(MeanAbsDifference(reader.Read(k).images[0], TestImage(0, k)), kMaxVideoError);
  }
}

// ffmpeg (scripts/setup.sh) re-times an OpenCV-written video so that its
// presentation times lose the frame at 0.06 s, as a camera dropping a frame does.
TEST(CaptureReader, VideoPresentationTimesShowADroppedFrame) {
  if (std::system("ffmpeg -version > /dev/null 2>&1") != 0) {
    GTEST_SKIP() << "ffmpeg is not installed (scripts/setup.sh installs it)";
  }
  Capture capture(2);
  const fs::path original = capture.WriteVideo(0, 8, ".avi", "MJPG");
  const fs::path video = capture / "cam0.mp4";
  const std::string command =
      "ffmpeg -v error -y -i " + original.string() +
      " -vf \"setpts='(N+gte(N\\,3))/(50*TB)'\" -fps_mode passthrough -c:v mpeg4 -q:v 2 " +
      video.string();
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  fs::remove(original);
  capture.WriteVideo(1, 9, ".avi", "MJPG");
  CaptureReader reader = CaptureReader::Open(capture.path());
  ASSERT_TRUE(reader.timing().by_time);
  const StreamTiming& cam0 = reader.timing().streams[0];
  ASSERT_EQ(cam0.dropped.size(), 1u) << reader.Describe();
  EXPECT_EQ(cam0.dropped[0].after_frame, 2);
  EXPECT_NEAR(cam0.dropped[0].time_s, 0.04, 1e-9);
  // Nine times 0.00 .. 0.16 s; 0.06 s is skipped.
  EXPECT_EQ(reader.frame_count(), 8);
  EXPECT_EQ(SourceFramesOf(reader, 0), (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7}));
  EXPECT_EQ(SourceFramesOf(reader, 1), (std::vector<int>{0, 1, 2, 4, 5, 6, 7, 8}));
  // Reads in any order return the images of the same time in both views
  // (the re-timed video cannot be sought by frame number).
  for (const int f : {5, 1, 7, 3, 0}) {
    const FrameSet set = reader.Read(f);
    EXPECT_LT(MeanAbsDifference(set.images[0], TestImage(0, set.source_frames[0])), kMaxVideoError)
        << f;
    EXPECT_LT(MeanAbsDifference(set.images[1], TestImage(1, set.source_frames[1])), kMaxVideoError)
        << f;
  }
}

}  // namespace
}  // namespace hair4d
