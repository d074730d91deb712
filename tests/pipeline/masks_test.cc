// MakeMasks on a small synthetic capture with background plates and its true masks in
// groundtruth/masks/ (a capture without masks, like a lab's): where the masks go, that
// existing masks are kept without force, the errors for bad plates and ranges, the eval
// figures and the report.
#include "pipeline/masks.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "core/io/capture_reader.h"
#include "core/io/image_io.h"
#include "core/util/error.h"
#include "core/util/file_util.h"
#include "data/synth/capture_writer.h"
#include "tests/support/temp_dir.h"

namespace hair4d {
namespace {

namespace fs = std::filesystem;

constexpr int kFrames = 2;
constexpr int kWidth = 320;
constexpr int kHeight = 240;
constexpr int kCameras = 4;
// The plate masks of the demo scene at this size score 0.82-0.89 per camera.
constexpr double kMinQuality = 0.75;

// The capture, rendered once per test binary; tests that write into it use a copy.
const fs::path& PlateCapture() {
  static testing::TempDir dir;
  static const fs::path path = [] {
    synth::SynthCaptureOptions options = synth::SynthPresetOptions("demo");
    options.out_dir = dir.path() / "capture";
    options.frames = kFrames;
    options.width = kWidth;
    options.height = kHeight;
    options.background_plates = true;
    options.masks_in_groundtruth = true;
    synth::WriteSynthCapture(options);
    return options.out_dir;
  }();
  return path;
}

fs::path CopyOfCapture(const testing::TempDir& dir) {
  const fs::path copy = dir / "capture";
  fs::copy(PlateCapture(), copy, fs::copy_options::recursive);
  return copy;
}

std::string CameraName(int c) { return "cam" + std::to_string(c); }

// The message of the ErrorType MakeMasks throws, or "" when it throws none.
template <typename ErrorType>
std::string ErrorOf(const MasksRequest& request) {
  try {
    MakeMasks(request, {});
  } catch (const ErrorType& e) {
    return e.what();
  }
  return "";
}

TEST(MakeMasks, WritesEveryFrameIntoTheCaptureMaskFolderByDefault) {
  const testing::TempDir dir;
  MasksRequest request;
  request.capture = CopyOfCapture(dir);
  std::vector<int> progress;
  std::string info;
  RunCallbacks callbacks;
  callbacks.progress = [&](int done, int total, int frame) {
    EXPECT_EQ(total, kFrames);
    EXPECT_EQ(frame, done == 0 ? 0 : done - 1);
    progress.push_back(done);
  };
  callbacks.info = [&](const std::string& text) { info += text; };
  const MasksReport report = MakeMasks(request, callbacks);

  EXPECT_EQ(progress, (std::vector<int>{0, 1, 2}));
  EXPECT_NE(info.find("masks: no"), std::string::npos) << info;
  EXPECT_EQ(report.out, request.capture / "masks");
  EXPECT_EQ(report.range.first, 0);
  EXPECT_EQ(report.range.last, kFrames);
  EXPECT_EQ(report.cameras.size(), static_cast<size_t>(kCameras));
  EXPECT_FALSE(report.eval);
  for (int c = 0; c < kCameras; ++c) {
    for (int f = 0; f < kFrames; ++f) {
      const cv::Mat mask =
          ReadGrayImage(request.capture / "masks" / CameraName(c) / FrameFileName(f, ".png"));
      EXPECT_EQ(mask.cols, kWidth);
      EXPECT_EQ(mask.rows, kHeight);
      EXPECT_GT(cv::countNonZero(mask), 0) << CameraName(c) << " frame " << f;
    }
  }
  // The report is built, and written only when asked.
  EXPECT_EQ(report.json_path, request.capture / "masks" / "masks.json");
  EXPECT_FALSE(fs::exists(report.json_path));
  WriteMasksReport(report);
  const nlohmann::json saved = nlohmann::json::parse(ReadFile(report.json_path));
  EXPECT_EQ(saved["command"], "masks");
  EXPECT_EQ(saved["per_frame"].size(), static_cast<size_t>(kFrames));
  EXPECT_EQ(saved["per_frame"][0]["cameras"].size(), static_cast<size_t>(kCameras));
  EXPECT_FALSE(saved.contains("eval"));
  // The capture now has masks.
  EXPECT_NE(CaptureReader::Open(request.capture).Describe().find("masks: yes"), std::string::npos);
}

TEST(MakeMasks, KeepsExistingMasksUnlessForced) {
  const testing::TempDir dir;
  MasksRequest request;
  request.capture = PlateCapture();
  request.out = dir / "masks";
  const fs::path existing = request.out / "cam0" / FrameFileName(0, ".png");
  fs::create_directories(existing.parent_path());
  WriteImage(existing, cv::Mat(kHeight, kWidth, CV_8UC1, cv::Scalar(0)));

  EXPECT_EQ(ErrorOf<IoError>(request),
            request.out.string() +
                ": holds masks already; --force overwrites them (or give another --out)");
  EXPECT_EQ(cv::countNonZero(ReadGrayImage(existing)), 0);
  EXPECT_FALSE(fs::exists(request.out / "cam1"));

  request.force = true;
  MakeMasks(request, {});
  EXPECT_GT(cv::countNonZero(ReadGrayImage(existing)), 0);
  EXPECT_TRUE(fs::exists(request.out / "cam3" / FrameFileName(kFrames - 1, ".png")));
}

TEST(MakeMasks, MissingPlateIsAnErrorNamingTheFile) {
  const testing::TempDir dir;
  MasksRequest request;
  request.capture = PlateCapture();
  request.plates = dir / "plates";
  request.out = dir / "masks";
  fs::copy(PlateCapture() / "plates", request.plates);
  fs::remove(request.plates / "cam1.png");
  EXPECT_EQ(ErrorOf<IoError>(request),
            (request.plates / "cam1.png").string() +
                ": no background plate for camera 'cam1' (film the empty rig and save one frame "
                "per camera as <plates>/<camera>.png, or give --plates DIR)");
  EXPECT_FALSE(fs::exists(request.out / "cam0" / FrameFileName(0, ".png")));
}

TEST(MakeMasks, PlateOfTheWrongSizeIsAnErrorNamingTheFile) {
  const testing::TempDir dir;
  MasksRequest request;
  request.capture = PlateCapture();
  request.plates = dir / "plates";
  request.out = dir / "masks";
  fs::copy(PlateCapture() / "plates", request.plates);
  WriteImage(request.plates / "cam2.png", cv::Mat(kHeight - 8, kWidth, CV_8UC3, cv::Scalar(90)));
  EXPECT_EQ(ErrorOf<MismatchError>(request),
            (request.plates / "cam2.png").string() + ": plate is 320x232, rig.json says 320x240");
  EXPECT_FALSE(fs::exists(request.out / "cam0" / FrameFileName(0, ".png")));
}

TEST(MakeMasks, PartOfTheCaptureOnlyOutsideItsMaskFolder) {
  const testing::TempDir dir;
  MasksRequest request;
  request.capture = PlateCapture();
  request.frames = "1:2";
  EXPECT_EQ(ErrorOf<OptionsError>(request),
            "--frames: '1:2' covers 1 of 2 frames, but masks in " +
                (PlateCapture() / "masks").string() +
                " must cover every frame (the capture reader requires it); use --out DIR to look "
                "at part of the capture");

  request.out = dir / "masks";
  const MasksReport report = MakeMasks(request, {});
  EXPECT_EQ(report.range.first, 1);
  EXPECT_EQ(report.range.last, 2);
  EXPECT_FALSE(fs::exists(request.out / "cam0" / FrameFileName(0, ".png")));
  EXPECT_TRUE(fs::exists(request.out / "cam0" / FrameFileName(1, ".png")));
}

TEST(MakeMasks, EvalScoresAgainstTheGroundTruthMasks) {
  const testing::TempDir dir;
  MasksRequest request;
  request.capture = PlateCapture();
  request.out = dir / "masks";
  request.eval = true;
  const MasksReport report = MakeMasks(request, {});

  ASSERT_TRUE(report.eval);
  EXPECT_EQ(report.eval->truth, PlateCapture() / "groundtruth" / "masks");
  ASSERT_EQ(report.eval->per_camera.size(), static_cast<size_t>(kCameras));
  MaskScores sum;
  for (int c = 0; c < kCameras; ++c) {
    const MaskScores& s = report.eval->per_camera[c];
    EXPECT_GT(s.hair, 0) << CameraName(c);
    EXPECT_GT(s.not_hair, 0) << CameraName(c);
    EXPECT_GE(s.Quality(), kMinQuality) << CameraName(c);
    sum += s;
  }
  EXPECT_EQ(sum.hair, report.eval->total.hair);
  EXPECT_EQ(sum.false_positive, report.eval->total.false_positive);
  EXPECT_EQ(sum.false_negative, report.eval->total.false_negative);

  const nlohmann::json& eval = report.json["eval"];
  EXPECT_EQ(eval["truth"], report.eval->truth.string());
  EXPECT_EQ(eval["band_px"], request.eval_options.band_px);
  EXPECT_EQ(eval["total"]["hair_pixels"], report.eval->total.hair);
  EXPECT_DOUBLE_EQ(eval["total"]["quality"].get<double>(), report.eval->total.Quality());
  ASSERT_EQ(eval["cameras"].size(), static_cast<size_t>(kCameras));
  EXPECT_EQ(eval["cameras"][2]["name"], "cam2");
  EXPECT_TRUE(report.json["per_frame"][1]["cameras"][3].contains("eval"));
}

TEST(MakeMasks, EvalWithoutGroundTruthIsAnErrorNamingTheFolder) {
  const testing::TempDir dir;
  MasksRequest request;
  request.capture = PlateCapture();
  request.out = dir / "masks";
  request.eval = true;
  request.truth = dir / "truth";
  EXPECT_EQ(ErrorOf<IoError>(request), (dir / "truth").string() + ": no ground-truth mask folder");
  EXPECT_FALSE(fs::exists(request.out / "cam0"));
}

}  // namespace
}  // namespace hair4d
