#include "core/util/file_util.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "core/util/error.h"

namespace hair4d {
namespace fs = std::filesystem;

namespace {

std::string ErrnoText(int err) { return std::strerror(err); }

// Flushes a written file to disk so that rename publishes complete content.
void SyncFile(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

}  // namespace

void EnsureWritableDirectory(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw IoError(dir.string(), "cannot create folder: " + ec.message());
  if (!fs::is_directory(dir)) throw IoError(dir.string(), "exists and is not a folder");
  if (::access(dir.c_str(), W_OK | X_OK) != 0) {
    throw IoError(dir.string(), "folder is not writable: " + ErrnoText(errno));
  }
}

fs::path TemporarySibling(const fs::path& final_path) {
  static std::atomic<int> counter{0};
  std::ostringstream name;
  name << final_path.stem().string() << ".tmp-" << ::getpid() << "-" << counter++
       << final_path.extension().string();
  return final_path.parent_path() / name.str();
}

void WriteAtomically(const fs::path& final_path,
                     const std::function<void(const fs::path& tmp)>& write) {
  const fs::path parent =
      final_path.parent_path().empty() ? fs::path(".") : final_path.parent_path();
  EnsureWritableDirectory(parent);
  const fs::path tmp = TemporarySibling(final_path);
  auto cleanup = [&tmp] {
    std::error_code ignored;
    fs::remove(tmp, ignored);
  };
  try {
    write(tmp);
  } catch (const Error& e) {
    cleanup();
    // Report the final name the user asked for, keep the reason.
    throw IoError(final_path.string(), e.reason());
  } catch (const std::exception& e) {
    cleanup();
    throw IoError(final_path.string(), std::string("cannot write: ") + e.what());
  }
  std::error_code ec;
  if (!fs::exists(tmp, ec)) {
    throw IoError(final_path.string(), "writer produced no file");
  }
  SyncFile(tmp);
  fs::rename(tmp, final_path, ec);
  if (ec) {
    cleanup();
    throw IoError(final_path.string(), "cannot rename temporary file: " + ec.message());
  }
}

void WriteFileAtomically(const fs::path& path, const std::string& bytes) {
  WriteAtomically(path, [&bytes](const fs::path& tmp) {
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (f == nullptr) throw IoError(tmp.string(), "cannot open for writing: " + ErrnoText(errno));
    const size_t written = std::fwrite(bytes.data(), 1, bytes.size(), f);
    const int write_errno = errno;
    const bool flushed = std::fflush(f) == 0 && ::fsync(::fileno(f)) == 0;
    const int flush_errno = errno;
    const bool closed = std::fclose(f) == 0;
    if (written != bytes.size()) {
      throw IoError(tmp.string(), "short write (" + ErrnoText(write_errno) + ")");
    }
    if (!flushed || !closed) throw IoError(tmp.string(), "cannot flush: " + ErrnoText(flush_errno));
  });
}

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    if (!fs::exists(path)) throw IoError(path.string(), "file does not exist");
    throw IoError(path.string(), "cannot open for reading");
  }
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw IoError(path.string(), "read failed");
  return buffer.str();
}

int RemoveTemporaryLeftovers(const fs::path& dir) {
  int removed = 0;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return 0;
  for (fs::recursive_directory_iterator it(dir, ec), end; it != end; it.increment(ec)) {
    if (ec) break;
    if (!it->is_regular_file(ec)) continue;
    if (it->path().filename().string().find(".tmp-") != std::string::npos) {
      if (fs::remove(it->path(), ec)) ++removed;
    }
  }
  return removed;
}

std::string FrameFileName(int frame, const std::string& extension) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%06d", frame);
  return buffer + extension;
}

}  // namespace hair4d
