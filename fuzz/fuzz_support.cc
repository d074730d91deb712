#include "fuzz/fuzz_support.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>

namespace hair4d::fuzz {
namespace fs = std::filesystem;

namespace {

// Removes its folder when the process exits normally.
struct Scratch {
  explicit Scratch(fs::path p) : path(std::move(p)) {
    std::error_code ec;
    fs::remove_all(path, ec);
    fs::create_directories(path, ec);
    if (ec) Fail("cannot create " + path.string() + ": " + ec.message());
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  fs::path path;
};

}  // namespace

const fs::path& ScratchDir(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Scratch>> dirs;
  std::unique_ptr<Scratch>& dir = dirs[name];
  if (!dir) {
    dir = std::make_unique<Scratch>(fs::temp_directory_path() /
                                    ("hair4d-fuzz-" + std::to_string(getpid()) + "-" + name));
  }
  return dir->path;
}

void WriteBytes(const fs::path& path, const uint8_t* data, size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) Fail("cannot write " + path.string());
}

void WriteBytes(const fs::path& path, const std::string& bytes) {
  WriteBytes(path, reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
}

void Fail(const std::string& what) {
  std::fprintf(stderr, "fuzz property violated: %s\n", what.c_str());
  std::abort();
}

}  // namespace hair4d::fuzz
