// Fuzz target: the frame decode path (core/io/image_io), as the capture reader
// uses it: the bytes are a frame file, read as a colour frame and as a mask.
// Either the read throws hair4d::Error (IoError/FormatError) or it returns a
// non-empty 8-bit image of the documented type; nothing else may escape.
#include <opencv2/core.hpp>
#include <string>

#include "core/io/image_io.h"
#include "core/util/error.h"
#include "fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::filesystem::path file = hair4d::fuzz::ScratchDir("image") / "000000.png";
  hair4d::fuzz::WriteBytes(file, data, size);
  try {
    const cv::Mat image = hair4d::ReadColorImage(file);
    if (image.empty() || image.type() != CV_8UC3) {
      hair4d::fuzz::Fail("ReadColorImage returned an empty or non-CV_8UC3 image");
    }
  } catch (const hair4d::Error&) {
  }
  try {
    const cv::Mat mask = hair4d::ReadGrayImage(file);
    if (mask.empty() || mask.type() != CV_8U) {
      hair4d::fuzz::Fail("ReadGrayImage returned an empty or non-CV_8U image");
    }
  } catch (const hair4d::Error&) {
  }
  return 0;
}
