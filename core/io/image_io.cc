#include "core/io/image_io.h"

#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "core/util/error.h"
#include "core/util/file_util.h"

namespace hair4d {
namespace fs = std::filesystem;

namespace {

cv::Mat Decode(const fs::path& path, int flags) {
  const std::string bytes = ReadFile(path);
  if (bytes.empty()) throw FormatError(path.string(), "file is empty");
  cv::Mat image;
  try {
    image = cv::imdecode(
        cv::Mat(1, static_cast<int>(bytes.size()), CV_8U, const_cast<char*>(bytes.data())), flags);
  } catch (const cv::Exception&) {
    image.release();
  }
  if (image.empty()) throw FormatError(path.string(), "cannot decode image (corrupt or truncated)");
  return image;
}

}  // namespace

cv::Mat ReadColorImage(const fs::path& path) { return Decode(path, cv::IMREAD_COLOR); }

cv::Mat ReadGrayImage(const fs::path& path) { return Decode(path, cv::IMREAD_GRAYSCALE); }

void WriteImage(const fs::path& path, const cv::Mat& image) {
  std::vector<uchar> bytes;
  bool ok = false;
  try {
    ok = cv::imencode(path.extension().string(), image, bytes);
  } catch (const cv::Exception& e) {
    throw FormatError(path.string(), std::string("cannot encode image: ") + e.err);
  }
  if (!ok) throw FormatError(path.string(), "cannot encode image");
  WriteFileAtomically(path, std::string(bytes.begin(), bytes.end()));
}

}  // namespace hair4d
