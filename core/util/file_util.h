// File-system helpers. Every output of hair4d is written atomically: to a
// temporary name in the destination folder, flushed, then renamed over the
// final name, so a killed run never leaves a half-written file under a final name.
#pragma once

#include <filesystem>
#include <functional>
#include <string>

namespace hair4d {

// Creates `dir` and its parents; throws IoError naming `dir` if it cannot, or if
// it is not writable.
void EnsureWritableDirectory(const std::filesystem::path& dir);

// Temporary sibling of `final_path` (same folder, so rename is atomic):
// "<name>.tmp-<pid>-<counter><ext>". The extension is kept so that libraries that
// choose a format by extension still work.
std::filesystem::path TemporarySibling(const std::filesystem::path& final_path);

// Calls `write(tmp)` to write the file under a temporary name, checks that the
// file exists, then renames it to `final_path`. On any failure the temporary file
// is removed and IoError (naming `final_path`) is thrown; an existing file at
// `final_path` is left untouched.
void WriteAtomically(const std::filesystem::path& final_path,
                     const std::function<void(const std::filesystem::path& tmp)>& write);

// Writes `bytes` to `path` atomically (fsync before rename). Detects short writes
// such as a full disk and reports them as IoError naming `path`.
void WriteFileAtomically(const std::filesystem::path& path, const std::string& bytes);

// Reads a whole file; IoError naming the path if it cannot.
std::string ReadFile(const std::filesystem::path& path);

// Removes leftovers "*.tmp-*" of earlier killed runs anywhere below `dir`
// (recursively). Returns how many were removed.
int RemoveTemporaryLeftovers(const std::filesystem::path& dir);

// "%06d" frame file name: FrameFileName(7, ".png") == "000007.png".
std::string FrameFileName(int frame, const std::string& extension);

}  // namespace hair4d
