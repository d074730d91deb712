// A small binary codec for the tracking state that lets a killed `hair4d track`
// or `hair4d run` resume exactly where it stopped (same outputs as an
// uninterrupted run). Little-endian host layout, a magic and a version up
// front; not an exchange format. Decoding errors throw FormatError.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

#include "core/util/error.h"

namespace hair4d::internal {

class StateWriter {
 public:
  template <typename T>
  void Put(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes_.append(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  template <typename T>
  void PutVector(const std::vector<T>& values) {
    Put<uint64_t>(values.size());
    for (const T& v : values) Put(v);
  }
  void PutVector(const std::vector<Eigen::Vector3d>& values) {
    Put<uint64_t>(values.size());
    for (const auto& v : values) {
      Put(v.x());
      Put(v.y());
      Put(v.z());
    }
  }
  void PutString(const std::string& s) {
    Put<uint64_t>(s.size());
    bytes_ += s;
  }
  const std::string& bytes() const { return bytes_; }

 private:
  std::string bytes_;
};

class StateReader {
 public:
  StateReader(const std::string& bytes, std::string source)
      : bytes_(bytes), source_(std::move(source)) {}
  template <typename T>
  T Get() {
    static_assert(std::is_trivially_copyable_v<T>);
    if (offset_ + sizeof(T) > bytes_.size())
      throw FormatError(source_, "tracking state is truncated");
    T value;
    std::memcpy(&value, bytes_.data() + offset_, sizeof(T));
    offset_ += sizeof(T);
    return value;
  }
  template <typename T>
  std::vector<T> GetVector() {
    const uint64_t n = Get<uint64_t>();
    if (n > (bytes_.size() - offset_) / std::max<size_t>(1, sizeof(T))) {
      throw FormatError(source_, "tracking state is corrupt (bad array length)");
    }
    std::vector<T> out(n);
    for (auto& v : out) v = Get<T>();
    return out;
  }
  std::vector<Eigen::Vector3d> GetPoints() {
    const uint64_t n = Get<uint64_t>();
    if (n > (bytes_.size() - offset_) / (3 * sizeof(double))) {
      throw FormatError(source_, "tracking state is corrupt (bad array length)");
    }
    std::vector<Eigen::Vector3d> out(n);
    for (auto& v : out) {
      v.x() = Get<double>();
      v.y() = Get<double>();
      v.z() = Get<double>();
    }
    return out;
  }
  std::string GetString() {
    const uint64_t n = Get<uint64_t>();
    if (n > bytes_.size() - offset_) throw FormatError(source_, "tracking state is truncated");
    std::string s = bytes_.substr(offset_, n);
    offset_ += n;
    return s;
  }
  bool done() const { return offset_ == bytes_.size(); }

  const std::string& source() const { return source_; }

 private:
  const std::string& bytes_;
  std::string source_;
  size_t offset_ = 0;
};

}  // namespace hair4d::internal
