#include "core/io/exr_map.h"

#include <Iex.h>
#include <ImathBox.h>
#include <ImathMatrix.h>
#include <ImfChannelList.h>
#include <ImfFloatAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfIO.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfMatrixAttribute.h>
#include <ImfOutputFile.h>
#include <ImfStringAttribute.h>

#include <algorithm>
#include <climits>
#include <cstdint>
#include <cstring>
#include <set>
#include <sstream>

#include "core/util/error.h"
#include "core/util/file_util.h"

namespace hair4d {
namespace fs = std::filesystem;

namespace {

constexpr const char* kAttrFormatVersion = "hair4d.format_version";
constexpr const char* kAttrKind = "hair4d.kind";
constexpr const char* kAttrCamera = "hair4d.camera";
constexpr const char* kAttrFrame = "hair4d.frame";
constexpr const char* kAttrUnits = "hair4d.units";
constexpr const char* kAttrK = "hair4d.K";
constexpr const char* kAttrCamFromWorld = "hair4d.cam_from_world";
constexpr const char* kAttrDepthMin = "hair4d.depth_min_m";
constexpr const char* kAttrDepthMax = "hair4d.depth_max_m";
constexpr const char* kAttrSourceViews = "hair4d.source_views";
constexpr const char* kDirectionChannels[3] = {"direction.x", "direction.y", "direction.z"};

// An in-memory Imf::OStream. OpenEXR writes the line-offset table from the
// OutputFile destructor and swallows errors there, so a full disk at that
// point would go unnoticed when writing to a file directly. Encoding into
// memory first and publishing the bytes with WriteFileAtomically (which
// detects short writes and fsync failures) keeps every failure visible.
class MemoryOStream : public Imf::OStream {
 public:
  MemoryOStream() : Imf::OStream("memory") {}

  void write(const char c[], int n) override {
    const size_t end = position_ + static_cast<size_t>(n);
    if (end > bytes_.size()) bytes_.resize(end);
    std::memcpy(&bytes_[position_], c, static_cast<size_t>(n));
    position_ = end;
  }
  uint64_t tellp() override { return position_; }
  void seekp(uint64_t pos) override { position_ = static_cast<size_t>(pos); }

  const std::string& bytes() const { return bytes_; }

 private:
  std::string bytes_;
  size_t position_ = 0;
};

std::string JoinNames(const std::vector<std::string>& names) {
  std::string out;
  for (size_t i = 0; i < names.size(); ++i) {
    if (i > 0) out += ",";
    out += names[i];
  }
  return out;
}

std::vector<std::string> SplitNames(const std::string& text) {
  std::vector<std::string> out;
  if (text.empty()) return out;
  std::string item;
  std::istringstream in(text);
  while (std::getline(in, item, ',')) out.push_back(item);
  if (text.back() == ',') out.push_back("");
  return out;
}

std::string SizeText(const cv::Mat& m) {
  return std::to_string(m.cols) + "x" + std::to_string(m.rows);
}

// Checks that the image can be written; throws FormatError naming `path`.
void ValidateForWrite(const fs::path& path, const ExrImage& image) {
  const std::string subject = path.string();
  if (image.channels.empty()) throw FormatError(subject, "no channels to write");
  std::set<std::string> names;
  const cv::Mat& first = image.channels.front().values;
  for (const ExrChannel& channel : image.channels) {
    if (channel.name.empty()) throw FormatError(subject, "channel with an empty name");
    if (!names.insert(channel.name).second) {
      throw FormatError(subject, "duplicate channel '" + channel.name + "'");
    }
    const cv::Mat& m = channel.values;
    if (m.empty()) throw FormatError(subject, "channel '" + channel.name + "' is empty");
    if (m.type() != CV_32FC1 && m.type() != CV_32SC1) {
      throw FormatError(subject,
                        "channel '" + channel.name + "' must be CV_32F or CV_32S with one channel");
    }
    if (m.size() != first.size()) {
      throw FormatError(subject, "channel '" + channel.name + "' is " + SizeText(m) +
                                     ", channel '" + image.channels.front().name + "' is " +
                                     SizeText(first) + "; all channels must have the same size");
    }
    if (m.type() == CV_32SC1) {
      double min_value = 0.0;
      cv::minMaxLoc(m, &min_value);
      if (min_value < 0) {
        throw FormatError(
            subject, "id channel '" + channel.name + "' has negative values (stored as uint32)");
      }
    }
  }
  for (const std::string& view : image.header.source_views) {
    if (view.find(',') != std::string::npos) {
      throw FormatError(subject, "source view name '" + view + "' contains ','");
    }
  }
}

Imf::Header MakeHeader(const ExrImage& image) {
  const cv::Mat& first = image.channels.front().values;
  Imf::Header header(first.cols, first.rows);
  header.compression() = Imf::ZIP_COMPRESSION;
  header.zipCompressionLevel() = 1;
  const ExrHeader& h = image.header;
  header.insert(kAttrFormatVersion, Imf::IntAttribute(kExrFormatVersion));
  header.insert(kAttrKind, Imf::StringAttribute(h.kind));
  header.insert(kAttrCamera, Imf::StringAttribute(h.camera));
  header.insert(kAttrFrame, Imf::IntAttribute(h.frame));
  header.insert(kAttrUnits, Imf::StringAttribute(h.units));
  Imath::M33f k;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) k[r][c] = static_cast<float>(h.K(r, c));
  }
  header.insert(kAttrK, Imf::M33fAttribute(k));
  Imath::M44f cam_from_world;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) cam_from_world[r][c] = static_cast<float>(h.cam_from_world(r, c));
  }
  header.insert(kAttrCamFromWorld, Imf::M44fAttribute(cam_from_world));
  header.insert(kAttrDepthMin, Imf::FloatAttribute(static_cast<float>(h.depth_min_m)));
  header.insert(kAttrDepthMax, Imf::FloatAttribute(static_cast<float>(h.depth_max_m)));
  header.insert(kAttrSourceViews, Imf::StringAttribute(JoinNames(h.source_views)));
  for (const ExrChannel& channel : image.channels) {
    const Imf::PixelType type = channel.values.type() == CV_32SC1 ? Imf::UINT : Imf::FLOAT;
    header.channels().insert(channel.name, Imf::Channel(type));
  }
  return header;
}

std::string EncodeExr(const ExrImage& image) {
  const Imf::Header header = MakeHeader(image);
  // Slices need continuous rows; CV_32S ids are >= 0, so their bits are the uint32 values.
  std::vector<cv::Mat> continuous;
  continuous.reserve(image.channels.size());
  Imf::FrameBuffer frame_buffer;
  for (const ExrChannel& channel : image.channels) {
    continuous.push_back(channel.values.isContinuous() ? channel.values : channel.values.clone());
    const cv::Mat& m = continuous.back();
    const Imf::PixelType type = m.type() == CV_32SC1 ? Imf::UINT : Imf::FLOAT;
    frame_buffer.insert(channel.name,
                        Imf::Slice(type, const_cast<char*>(reinterpret_cast<const char*>(m.data)),
                                   sizeof(float), m.step[0]));
  }
  MemoryOStream stream;
  {
    Imf::OutputFile file(stream, header);
    file.setFrameBuffer(frame_buffer);
    file.writePixels(continuous.front().rows);
  }
  return stream.bytes();
}

std::string ReadString(const Imf::Header& header, const char* name) {
  const auto* a = header.findTypedAttribute<Imf::StringAttribute>(name);
  return a != nullptr ? a->value() : std::string();
}

ExrHeader ParseHeader(const Imf::Header& header, const std::string& subject) {
  ExrHeader h;
  const auto* version = header.findTypedAttribute<Imf::IntAttribute>(kAttrFormatVersion);
  if (version == nullptr) {
    throw FormatError(subject,
                      std::string("not a hair4d map (no '") + kAttrFormatVersion + "' attribute)");
  }
  h.format_version = version->value();
  if (h.format_version > kExrFormatVersion || h.format_version < 1) {
    throw FormatError(subject, "format version " + std::to_string(h.format_version) +
                                   " is not supported (this build reads versions 1.." +
                                   std::to_string(kExrFormatVersion) + ")");
  }
  h.kind = ReadString(header, kAttrKind);
  h.camera = ReadString(header, kAttrCamera);
  h.units = ReadString(header, kAttrUnits);
  if (const auto* a = header.findTypedAttribute<Imf::IntAttribute>(kAttrFrame)) {
    h.frame = a->value();
  }
  if (const auto* a = header.findTypedAttribute<Imf::M33fAttribute>(kAttrK)) {
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) h.K(r, c) = a->value()[r][c];
    }
  }
  if (const auto* a = header.findTypedAttribute<Imf::M44fAttribute>(kAttrCamFromWorld)) {
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) h.cam_from_world(r, c) = a->value()[r][c];
    }
  }
  if (const auto* a = header.findTypedAttribute<Imf::FloatAttribute>(kAttrDepthMin)) {
    h.depth_min_m = a->value();
  }
  if (const auto* a = header.findTypedAttribute<Imf::FloatAttribute>(kAttrDepthMax)) {
    h.depth_max_m = a->value();
  }
  h.source_views = SplitNames(ReadString(header, kAttrSourceViews));
  return h;
}

ExrImage DecodeExr(const fs::path& path) {
  const std::string subject = path.string();
  Imf::InputFile file(path.c_str());
  const Imf::Header& header = file.header();
  ExrImage image;
  image.header = ParseHeader(header, subject);

  const Imath::Box2i data_window = header.dataWindow();
  const int64_t width = int64_t{data_window.max.x} - data_window.min.x + 1;
  const int64_t height = int64_t{data_window.max.y} - data_window.min.y + 1;
  if (width <= 0 || height <= 0 || width > INT_MAX / 4 || height > INT_MAX / 4) {
    throw FormatError(subject, "invalid data window");
  }
  Imf::FrameBuffer frame_buffer;
  for (auto it = header.channels().begin(); it != header.channels().end(); ++it) {
    const Imf::Channel& channel = it.channel();
    if (channel.xSampling != 1 || channel.ySampling != 1) {
      throw FormatError(subject, std::string("channel '") + it.name() +
                                     "' is subsampled, which hair4d maps never are");
    }
    // HALF channels are widened to float by OpenEXR; UINT stays 32-bit.
    const bool is_uint = channel.type == Imf::UINT;
    ExrChannel out;
    out.name = it.name();
    out.values =
        cv::Mat(static_cast<int>(height), static_cast<int>(width), is_uint ? CV_32SC1 : CV_32FC1);
    frame_buffer.insert(
        it.name(), Imf::Slice::Make(is_uint ? Imf::UINT : Imf::FLOAT, out.values.data, data_window,
                                    sizeof(float), out.values.step[0]));
    image.channels.push_back(out);
  }
  if (image.channels.empty()) throw FormatError(subject, "file has no channels");
  file.setFrameBuffer(frame_buffer);
  file.readPixels(data_window.min.y, data_window.max.y);
  for (const ExrChannel& channel : image.channels) {
    if (channel.values.type() != CV_32SC1) continue;
    double min_value = 0.0;
    cv::minMaxLoc(channel.values, &min_value);
    if (min_value < 0) {
      throw FormatError(subject, "id channel '" + channel.name + "' has values above 2^31-1");
    }
  }
  return image;
}

void CheckFloatChannel(const cv::Mat& m, const std::string& name, const cv::Size& size,
                       const std::string& subject) {
  if (m.type() != CV_32FC1) {
    throw FormatError(subject, "channel '" + name + "' must be float32 (CV_32F)");
  }
  if (m.size() != size) {
    throw FormatError(subject, "channel '" + name + "' is " + SizeText(m) + ", expected " +
                                   std::to_string(size.width) + "x" + std::to_string(size.height));
  }
}

}  // namespace

const cv::Mat& ExrImage::Channel(const std::string& name, const std::string& source) const {
  for (const ExrChannel& channel : channels) {
    if (channel.name == name) return channel.values;
  }
  throw FormatError(source, "channel '" + name + "' is missing");
}

bool ExrImage::HasChannel(const std::string& name) const {
  return std::any_of(channels.begin(), channels.end(),
                     [&name](const ExrChannel& c) { return c.name == name; });
}

void WriteExr(const fs::path& path, const ExrImage& image) {
  ValidateForWrite(path, image);
  std::string bytes;
  try {
    bytes = EncodeExr(image);
  } catch (const std::exception& e) {
    throw FormatError(path.string(), std::string("cannot encode OpenEXR: ") + e.what());
  }
  WriteFileAtomically(path, bytes);
}

ExrImage ReadExr(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IoError(path.string(), "file does not exist");
  if (!fs::is_regular_file(path, ec)) throw IoError(path.string(), "not a regular file");
  try {
    return DecodeExr(path);
  } catch (const Error&) {
    throw;
  } catch (const Iex::ErrnoExc& e) {
    throw IoError(path.string(), std::string("cannot read: ") + e.what());
  } catch (const std::exception& e) {
    // Iex::BaseExc derives from std::exception: corrupt, truncated or not OpenEXR.
    throw FormatError(
        path.string(),
        std::string("not a readable OpenEXR file (corrupt or truncated): ") + e.what());
  }
}

void WriteDepthMap(const fs::path& path, const DepthMapFile& map) {
  const std::string subject = path.string();
  if (map.depth_m.empty()) throw FormatError(subject, "depth map is empty");
  CheckFloatChannel(map.depth_m, "Z", map.depth_m.size(), subject);
  ExrImage image;
  image.header = map.header;
  if (image.header.kind.empty()) image.header.kind = "depth";
  if (image.header.units.empty()) image.header.units = "metres";
  image.channels.push_back({"Z", map.depth_m});
  if (!map.confidence.empty()) {
    CheckFloatChannel(map.confidence, "confidence", map.depth_m.size(), subject);
    image.channels.push_back({"confidence", map.confidence});
  }
  if (!map.hidden.empty()) {
    CheckFloatChannel(map.hidden, "hidden", map.depth_m.size(), subject);
    image.channels.push_back({"hidden", map.hidden});
  }
  WriteExr(path, image);
}

DepthMapFile ReadDepthMap(const fs::path& path) {
  const std::string subject = path.string();
  ExrImage image = ReadExr(path);
  DepthMapFile map;
  map.header = image.header;
  map.depth_m = image.Channel("Z", subject);
  CheckFloatChannel(map.depth_m, "Z", map.depth_m.size(), subject);
  if (image.HasChannel("confidence")) {
    map.confidence = image.Channel("confidence", subject);
    CheckFloatChannel(map.confidence, "confidence", map.depth_m.size(), subject);
  }
  if (image.HasChannel("hidden")) {
    map.hidden = image.Channel("hidden", subject);
    CheckFloatChannel(map.hidden, "hidden", map.depth_m.size(), subject);
  }
  return map;
}

void WriteOrientationField(const fs::path& path, const OrientationFile& field) {
  const std::string subject = path.string();
  if (field.re.empty()) throw FormatError(subject, "orientation field is empty");
  const cv::Size size = field.re.size();
  CheckFloatChannel(field.re, "orientation.re", size, subject);
  CheckFloatChannel(field.im, "orientation.im", size, subject);
  CheckFloatChannel(field.confidence, "confidence", size, subject);
  ExrImage image;
  image.header = field.header;
  if (image.header.kind.empty()) image.header.kind = "orientation";
  image.channels.push_back({"orientation.re", field.re});
  image.channels.push_back({"orientation.im", field.im});
  image.channels.push_back({"confidence", field.confidence});
  WriteExr(path, image);
}

OrientationFile ReadOrientationField(const fs::path& path) {
  const std::string subject = path.string();
  ExrImage image = ReadExr(path);
  OrientationFile field;
  field.header = image.header;
  field.re = image.Channel("orientation.re", subject);
  field.im = image.Channel("orientation.im", subject);
  field.confidence = image.Channel("confidence", subject);
  const cv::Size size = field.re.size();
  CheckFloatChannel(field.re, "orientation.re", size, subject);
  CheckFloatChannel(field.im, "orientation.im", size, subject);
  CheckFloatChannel(field.confidence, "confidence", size, subject);
  return field;
}

void WriteDirectionMap(const fs::path& path, const DirectionMapFile& map) {
  const std::string subject = path.string();
  if (map.direction.empty()) throw FormatError(subject, "direction map is empty");
  if (map.direction.type() != CV_32FC3) {
    throw FormatError(subject, "direction map must be float32 with 3 channels (CV_32FC3)");
  }
  std::vector<cv::Mat> xyz;
  cv::split(map.direction, xyz);
  ExrImage image;
  image.header = map.header;
  if (image.header.kind.empty()) image.header.kind = "direction";
  if (image.header.units.empty()) image.header.units = "unit vector, world frame";
  for (int c = 0; c < 3; ++c) image.channels.push_back({kDirectionChannels[c], xyz[c]});
  WriteExr(path, image);
}

DirectionMapFile ReadDirectionMap(const fs::path& path) {
  const std::string subject = path.string();
  ExrImage image = ReadExr(path);
  DirectionMapFile map;
  map.header = image.header;
  std::vector<cv::Mat> xyz;
  for (int c = 0; c < 3; ++c) {
    xyz.push_back(image.Channel(kDirectionChannels[c], subject));
    CheckFloatChannel(xyz[c], kDirectionChannels[c], xyz[0].size(), subject);
  }
  cv::merge(xyz, map.direction);
  return map;
}

}  // namespace hair4d
