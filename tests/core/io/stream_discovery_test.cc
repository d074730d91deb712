#include "core/io/stream_discovery.h"

#include <gtest/gtest.h>

#include <functional>

#include "core/util/error.h"
#include "core/util/file_util.h"
#include "tests/support/temp_dir.h"
#include "tests/support/thrown.h"

namespace hair4d {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

using testing::Thrown;

// Discovery reads file names only, so the frame files hold placeholder bytes.
void WriteFile(const fs::path& file) {
  fs::create_directories(file.parent_path());
  WriteFileAtomically(file, "not decoded");
}

// <folder>/000000<extension> .. frames - 1.
void WriteFrames(const fs::path& folder, int frames, const std::string& extension = ".png") {
  for (int k = 0; k < frames; ++k) WriteFile(folder / FrameFileName(k, extension));
}

TEST(StreamDiscovery, FindsAnImageFolderAndItsTimestamps) {
  TempDir capture;
  WriteFrames(capture / "cam0", 4, ".jpg");
  StreamLocation stream = FindCameraStream(capture.path(), "cam0");
  EXPECT_EQ(stream.kind, StreamKind::kImageFolder);
  EXPECT_EQ(stream.path, capture / "cam0");
  EXPECT_EQ(stream.frames.folder, capture / "cam0");
  EXPECT_EQ(stream.frames.extension, ".jpg");
  EXPECT_EQ(stream.frames.frame_count, 4);
  EXPECT_TRUE(stream.timestamps_file.empty());

  WriteFile(capture / "cam0" / "timestamps.csv");
  stream = FindCameraStream(capture.path(), "cam0");
  EXPECT_EQ(stream.timestamps_file, capture / "cam0" / "timestamps.csv");
}

TEST(StreamDiscovery, FindsAVideoOfEachExtension) {
  for (const std::string extension : {".mp4", ".avi", ".mkv", ".mov"}) {
    TempDir capture;
    WriteFile(capture / ("cam0" + extension));
    const StreamLocation stream = FindCameraStream(capture.path(), "cam0");
    EXPECT_EQ(stream.kind, StreamKind::kVideo) << extension;
    EXPECT_EQ(stream.path, capture / ("cam0" + extension));
    EXPECT_EQ(stream.frames.frame_count, 0) << "a video's frames are counted by decoding it";
  }
}

TEST(StreamDiscovery, IgnoresFilesThatAreNotFrames) {
  TempDir capture;
  WriteFrames(capture / "cam0", 2);
  WriteFile(capture / "cam0" / "preview.png");
  WriteFile(capture / "cam0" / "000007.txt");
  WriteFile(capture / "cam0" / "notes.md");
  fs::create_directories(capture / "cam0" / "000002.png");  // a folder, not a frame file
  const FrameFolder frames = ScanFrameFolder(capture / "cam0", "cam0", {".png", ".jpg"});
  EXPECT_EQ(frames.extension, ".png");
  EXPECT_EQ(frames.frame_count, 2);
}

TEST(StreamDiscovery, MissingCameraStreamNamesFolderAndCamera) {
  TempDir capture;
  WriteFrames(capture / "cam0", 3);
  const std::string message = Thrown<IoError>([&] { FindCameraStream(capture.path(), "cam1"); });
  EXPECT_EQ(message.rfind((capture / "cam1").string() + ": no stream for camera 'cam1'", 0), 0u)
      << message;
  EXPECT_NE(message.find("cam1.{mp4,avi,mkv,mov}"), std::string::npos) << message;
  EXPECT_EQ(message, (capture / "cam1").string() + ": no stream for camera 'cam1': expected " +
                         "folder " + (capture / "cam1").string() +
                         "/ with 000000.png, 000001.png, ... or a video " +
                         (capture / "cam1").string() + ".{mp4,avi,mkv,mov}");
}

TEST(StreamDiscovery, MissingFrameInTheMiddleNamesTheFile) {
  TempDir capture;
  WriteFrames(capture / "cam0", 6);
  fs::remove(capture / "cam0" / "000002.png");
  fs::remove(capture / "cam0" / "000004.png");
  EXPECT_EQ(Thrown<IoError>([&] { FindCameraStream(capture.path(), "cam0"); }),
            (capture / "cam0" / "000002.png").string() +
                ": frame 2 is missing (camera 'cam0' has frames up to 000005.png)");
}

TEST(StreamDiscovery, MissingFirstFrameNamesTheFile) {
  TempDir capture;
  WriteFrames(capture / "cam0", 3);
  fs::remove(capture / "cam0" / "000000.png");
  EXPECT_EQ(Thrown<IoError>([&] {
              FindCameraStream(capture.path(), "cam0");
            }).rfind((capture / "cam0" / "000000.png").string() + ": frame 0 is missing", 0),
            0u);
}

TEST(StreamDiscovery, EmptyCameraFolderIsAnError) {
  TempDir capture;
  fs::create_directories(capture / "cam0");
  EXPECT_EQ(Thrown<IoError>([&] { FindCameraStream(capture.path(), "cam0"); }),
            (capture / "cam0").string() +
                ": no frames for camera 'cam0' (expected 000000.png or .jpg, 000001...)");
}

TEST(StreamDiscovery, BadlyNumberedFrameFileIsAnError) {
  TempDir capture;
  WriteFrames(capture / "cam0", 2);
  WriteFile(capture / "cam0" / "02.png");
  EXPECT_EQ(
      Thrown<FormatError>([&] { FindCameraStream(capture.path(), "cam0"); }),
      (capture / "cam0" / "02.png").string() + ": frame file names must be %06d.png (000002.png)");
}

TEST(StreamDiscovery, FrameNumberOfMoreThanNineDigitsIsAnError) {
  TempDir capture;
  WriteFrames(capture / "cam0", 1);
  WriteFile(capture / "cam0" / "1234567890.png");
  EXPECT_EQ(Thrown<FormatError>([&] { FindCameraStream(capture.path(), "cam0"); }),
            (capture / "cam0" / "1234567890.png").string() + ": frame number too large");
}

TEST(StreamDiscovery, MixedPngAndJpgIsAnError) {
  TempDir capture;
  WriteFrames(capture / "cam0", 2);
  WriteFile(capture / "cam0" / "000002.jpg");
  EXPECT_EQ(
      Thrown<FormatError>([&] { FindCameraStream(capture.path(), "cam0"); }),
      (capture / "cam0").string() + ": mixes .jpg and .png frames; use one format per camera");
}

TEST(StreamDiscovery, FolderAndVideoForOneCameraIsAmbiguous) {
  TempDir capture;
  WriteFrames(capture / "cam0", 2);
  WriteFile(capture / "cam0.avi");
  const std::string message =
      Thrown<FormatError>([&] { FindCameraStream(capture.path(), "cam0"); });
  EXPECT_NE(message.find("camera 'cam0' has more than one stream"), std::string::npos) << message;
  EXPECT_EQ(message, capture.path().string() + ": camera 'cam0' has more than one stream (" +
                         (capture / "cam0").string() + "/, " + (capture / "cam0.avi").string() +
                         "); keep one");

  // Two videos, no folder.
  fs::remove_all(capture / "cam0");
  WriteFile(capture / "cam0.mp4");
  EXPECT_EQ(Thrown<FormatError>([&] { FindCameraStream(capture.path(), "cam0"); }),
            capture.path().string() + ": camera 'cam0' has more than one stream (" +
                (capture / "cam0.mp4").string() + ", " + (capture / "cam0.avi").string() +
                "); keep one");
}

TEST(StreamDiscovery, CameraNameMustBeAPlainFolderName) {
  TempDir capture;
  for (const std::string name : {"masks", ".", "..", "a/b"}) {
    EXPECT_EQ(Thrown<FormatError>([&] { FindCameraStream(capture.path(), name); }),
              (capture / "rig.json").string() + ": camera '" + name +
                  "': camera name must be a plain folder name (not 'masks', '.', '..', or "
                  "containing '/') to find its stream");
  }
}

TEST(StreamDiscovery, MasksFolderMeansMasksForEveryCamera) {
  TempDir capture;
  EXPECT_FALSE(HasMasks(capture.path()));
  fs::create_directories(capture / "masks");
  EXPECT_TRUE(HasMasks(capture.path()));
  WriteFrames(capture / "masks" / "cam0", 3);
  const FrameFolder masks = FindCameraMasks(capture.path(), "cam0", 3);
  EXPECT_EQ(masks.folder, capture / "masks" / "cam0");
  EXPECT_EQ(masks.extension, ".png");
  EXPECT_EQ(masks.frame_count, 3);
}

TEST(StreamDiscovery, MasksMustCoverEveryCameraAndFrame) {
  TempDir capture;
  WriteFrames(capture / "masks" / "cam0", 3);
  EXPECT_EQ(Thrown<IoError>([&] { FindCameraMasks(capture.path(), "cam1", 3); }),
            (capture / "masks" / "cam1").string() +
                ": no masks for camera 'cam1' (masks/ exists, so every camera needs masks)");
  WriteFrames(capture / "masks" / "cam1", 2);
  EXPECT_EQ(
      Thrown<MismatchError>([&] { FindCameraMasks(capture.path(), "cam1", 3); }),
      (capture / "masks" / "cam1").string() + ": 2 mask frames, but camera 'cam1' has 3 frames");
  // Masks are PNG only.
  WriteFrames(capture / "masks" / "cam2", 2, ".jpg");
  EXPECT_EQ(Thrown<IoError>([&] { FindCameraMasks(capture.path(), "cam2", 2); }),
            (capture / "masks" / "cam2").string() +
                ": no frames for camera 'cam2' (expected 000000.png, 000001...)");
}

}  // namespace
}  // namespace hair4d
