// 8-bit images (PNG, JPEG) read and written through OpenCV, with hair4d's
// error rules: a missing or undecodable file is an IoError/FormatError naming
// the file; writes are atomic (temporary name, then rename).
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>

namespace hair4d {

// Reads a colour image as CV_8UC3 (BGR). Throws IoError if missing,
// FormatError if it cannot be decoded (corrupt or truncated).
cv::Mat ReadColorImage(const std::filesystem::path& path);

// Reads a single-channel 8-bit image (masks). Same errors as ReadColorImage.
cv::Mat ReadGrayImage(const std::filesystem::path& path);

// Writes any 8- or 16-bit image OpenCV can encode for the extension of `path`.
void WriteImage(const std::filesystem::path& path, const cv::Mat& image);

}  // namespace hair4d
