// A tiny tmpfs mounted inside a test folder, to provoke "disk full" for real.
// Needs CAP_SYS_ADMIN (tests run as root in CI); where mounting is refused,
// mounted() is false and the test should GTEST_SKIP with reason().
// Header-only so that util and io tests can share it; candidates for tests/support.
#pragma once

#include <sys/mount.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>

namespace hair4d::testing {

class FullDisk {
 public:
  // Mounts a tmpfs of `size_bytes` at `dir` (created if needed).
  FullDisk(const std::filesystem::path& dir, long size_bytes) : dir_(dir) {
    std::error_code ec;
    std::filesystem::create_directories(dir_, ec);
    const std::string options = "size=" + std::to_string(size_bytes);
    if (::mount("tmpfs", dir_.c_str(), "tmpfs", 0, options.c_str()) == 0) {
      mounted_ = true;
    } else {
      reason_ = "cannot mount a small tmpfs to simulate a full disk (" +
                std::string(std::strerror(errno)) + "); needs root / CAP_SYS_ADMIN";
    }
  }
  ~FullDisk() {
    if (mounted_) ::umount2(dir_.c_str(), MNT_DETACH);
  }
  FullDisk(const FullDisk&) = delete;
  FullDisk& operator=(const FullDisk&) = delete;

  bool mounted() const { return mounted_; }
  const std::string& reason() const { return reason_; }
  const std::filesystem::path& path() const { return dir_; }

 private:
  std::filesystem::path dir_;
  bool mounted_ = false;
  std::string reason_;
};

}  // namespace hair4d::testing
