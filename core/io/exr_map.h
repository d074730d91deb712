// OpenEXR float maps: depth maps, orientation fields and ground-truth maps.
//
// Channels are float32 (or uint32 for id channels) at full resolution, ZIP
// compressed. Header attributes describe the map so that a file explains itself:
//   hair4d.format_version (int)     kExrFormatVersion
//   hair4d.kind            (string) "depth", "orientation", "groundtruth_depth", ...
//   hair4d.camera          (string) camera name
//   hair4d.frame           (int)    frame index
//   hair4d.units           (string) "metres" for Z
//   hair4d.K               (m33f)   intrinsics
//   hair4d.cam_from_world  (m44f)   [R t; 0 1]
//   hair4d.depth_min_m, hair4d.depth_max_m (float)   label range, NaN if unknown
//   hair4d.source_views    (string) comma-separated camera names
// Depth maps: channels "Z" (metres, z along the optical axis, NaN = invalid) and
// "confidence" in [0,1]. Orientation fields: "orientation.re", "orientation.im"
// (O = F e^{2i theta}) and "confidence" (F). Direction maps: "direction.x", "direction.y",
// "direction.z", a unit 3D tangent in the world frame (sign arbitrary, NaN = invalid).
//
// Matrix and depth-range attributes are float32 in the file (m33f, m44f, float),
// so they round-trip to float precision. The file is encoded in memory and
// published with WriteFileAtomically, so a full disk is always reported.
// OpenEXR stores channels sorted by name; ReadExr returns them in that order.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <limits>
#include <map>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace hair4d {

constexpr int kExrFormatVersion = 1;

struct ExrHeader {
  std::string kind;
  std::string camera;
  int frame = -1;
  std::string units;
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  Eigen::Matrix4d cam_from_world = Eigen::Matrix4d::Identity();
  double depth_min_m = std::numeric_limits<double>::quiet_NaN();
  double depth_max_m = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::string> source_views;
  int format_version = kExrFormatVersion;
};

// One named channel: CV_32F (HALF is not used) or CV_32S (stored as UINT, values >= 0).
struct ExrChannel {
  std::string name;
  cv::Mat values;
};

struct ExrImage {
  ExrHeader header;
  std::vector<ExrChannel> channels;
  // The channel called `name`; throws FormatError naming `source` if absent.
  const cv::Mat& Channel(const std::string& name, const std::string& source) const;
  bool HasChannel(const std::string& name) const;
};

// Writes all channels (same size) atomically. Throws FormatError naming `path`
// for channels that cannot be stored (empty, wrong type, different sizes,
// duplicate names, negative ids) and IoError naming `path` if the file cannot
// be written. Always writes format version kExrFormatVersion.
void WriteExr(const std::filesystem::path& path, const ExrImage& image);

// Reads every channel and the hair4d attributes. Throws IoError if missing,
// FormatError if corrupt, of a newer format version, or not a hair4d file.
ExrImage ReadExr(const std::filesystem::path& path);

// Depth map of one reference view.
struct DepthMapFile {
  ExrHeader header;    // kind "depth"
  cv::Mat depth_m;     // CV_32F, NaN invalid
  cv::Mat confidence;  // CV_32F in [0,1]; may be empty (e.g. ground truth), then not stored
  cv::Mat hidden;      // CV_32F, 1 = hidden by other views' surfaces, else 0; may be empty
};
// Writes channel "Z" (and "confidence", "hidden" when present). An empty kind becomes
// "depth" and empty units "metres". Throws FormatError for wrong types/sizes.
void WriteDepthMap(const std::filesystem::path& path, const DepthMapFile& map);
// Requires "Z"; "confidence" and "hidden" are read when present, else left empty.
DepthMapFile ReadDepthMap(const std::filesystem::path& path);

// Complex orientation field of one view and pyramid level.
struct OrientationFile {
  ExrHeader header;    // kind "orientation"
  cv::Mat re, im;      // CV_32F, O = F e^{2i theta}
  cv::Mat confidence;  // CV_32F, F
};
// All three channels are required, CV_32F, same size. Empty kind becomes "orientation".
void WriteOrientationField(const std::filesystem::path& path, const OrientationFile& field);
OrientationFile ReadOrientationField(const std::filesystem::path& path);

// Strand-direction map of one reference view (the strand-level stereo's tangents).
struct DirectionMapFile {
  ExrHeader header;   // kind "direction"
  cv::Mat direction;  // CV_32FC3, (x, y, z) unit tangent in the world frame, NaN invalid
};
// Writes channels "direction.x", "direction.y", "direction.z". An empty kind becomes
// "direction", empty units "unit vector, world frame". Throws FormatError naming `path`
// for an empty map or one that is not CV_32FC3.
void WriteDirectionMap(const std::filesystem::path& path, const DirectionMapFile& map);
// Requires the three channels, float32, of one size; FormatError naming `path` otherwise.
DirectionMapFile ReadDirectionMap(const std::filesystem::path& path);

}  // namespace hair4d
