// Fuzz target: a whole capture folder through CaptureReader (core/io/
// capture_reader). A one-camera 8x6 capture with three good frames; the first
// input byte chooses which file the remaining bytes replace:
//   0: frame 1 (cam0/000001.png)      1: mask 1 (masks/cam0/000001.png)
//   2: cam0/timestamps.csv            3: rig.json
// Open() and reading every frame either succeed or throw hair4d::Error; a
// successful open gives 1 <= frame_count <= 3 and frames of the rig's size.
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "core/io/capture_reader.h"
#include "core/io/rig_json.h"
#include "core/util/error.h"
#include "core/util/file_util.h"
#include "fuzz/fuzz_support.h"

namespace {

namespace fs = std::filesystem;
constexpr int kWidth = 8;
constexpr int kHeight = 6;
constexpr int kFrames = 3;

std::string Png(const cv::Mat& image) {
  std::vector<uchar> bytes;
  if (!cv::imencode(".png", image, bytes)) hair4d::fuzz::Fail("cannot encode a PNG");
  return std::string(bytes.begin(), bytes.end());
}

struct GoodCapture {
  std::string rig_json;
  std::vector<std::string> frames, masks;
  std::string timestamps;

  GoodCapture() {
    hair4d::Rig rig;
    rig.frame_rate_hz = 100;
    hair4d::Camera camera;
    camera.name = "cam0";
    camera.width = kWidth;
    camera.height = kHeight;
    camera.fx = camera.fy = 10;
    camera.cx = 3.5;
    camera.cy = 2.5;
    rig.cameras.push_back(camera);
    rig_json = hair4d::RigToJson(rig);
    timestamps = "frame,time_s\n";
    for (int k = 0; k < kFrames; ++k) {
      frames.push_back(Png(cv::Mat(kHeight, kWidth, CV_8UC3, cv::Scalar(10 * k, 50, 200))));
      masks.push_back(Png(cv::Mat(kHeight, kWidth, CV_8U, cv::Scalar(k % 2 ? 255 : 0))));
      timestamps += std::to_string(k) + "," + std::to_string(0.01 * k) + "\n";
    }
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  static const GoodCapture good;
  const fs::path dir = hair4d::fuzz::ScratchDir("capture");
  const int target = data[0] % 4;
  const std::string fuzzed(reinterpret_cast<const char*>(data) + 1, size - 1);

  fs::create_directories(dir / "cam0");
  fs::create_directories(dir / "masks" / "cam0");
  hair4d::fuzz::WriteBytes(dir / "rig.json", target == 3 ? fuzzed : good.rig_json);
  for (int k = 0; k < kFrames; ++k) {
    const std::string name = hair4d::FrameFileName(k, ".png");
    hair4d::fuzz::WriteBytes(dir / "cam0" / name, target == 0 && k == 1 ? fuzzed : good.frames[k]);
    hair4d::fuzz::WriteBytes(dir / "masks" / "cam0" / name,
                             target == 1 && k == 1 ? fuzzed : good.masks[k]);
  }
  hair4d::fuzz::WriteBytes(dir / "cam0" / "timestamps.csv", target == 2 ? fuzzed : good.timestamps);
  try {
    hair4d::CaptureReader reader = hair4d::CaptureReader::Open(dir);
    (void)reader.Describe();
    if (reader.frame_count() < 1 || reader.frame_count() > kFrames) {
      hair4d::fuzz::Fail("frame_count " + std::to_string(reader.frame_count()));
    }
    const hair4d::Camera& camera = reader.rig().cameras.front();
    for (int f = 0; f < reader.frame_count(); ++f) {
      try {
        const hair4d::FrameSet set = reader.Read(f);
        if (set.images.size() != reader.rig().cameras.size() ||
            set.images[0].cols != camera.width || set.images[0].rows != camera.height ||
            set.images[0].type() != CV_8UC3) {
          hair4d::fuzz::Fail("Read returned a frame of the wrong size or type");
        }
      } catch (const hair4d::Error&) {
      }
    }
  } catch (const hair4d::Error&) {
  }
  return 0;
}
