// A fresh folder per test, removed when the test ends (kept when
// HAIR4D_KEEP_TEST_DIRS is set, for debugging).
#pragma once

#include <filesystem>
#include <string>

namespace hair4d::testing {

class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// Path of the built hair4d executable (the HAIR4D_BINARY environment variable
// if set, else the build's own), for end-to-end tests.
std::string Hair4dBinary();

// Runs a shell command; returns its exit status and captures stdout+stderr.
struct CommandResult {
  int exit_code = -1;
  std::string output;
};
CommandResult RunCommand(const std::string& command);

// "<Hair4dBinary()> <args>", for RunCommand.
std::string Hair4d(const std::string& args);

// Expects a command that failed with "error: " and `must_contain` in its output, not an abort.
void ExpectError(const CommandResult& result, const std::string& must_contain);

}  // namespace hair4d::testing
