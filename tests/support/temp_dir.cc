#include "tests/support/temp_dir.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

namespace hair4d::testing {
namespace fs = std::filesystem;

TempDir::TempDir() {
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = info != nullptr ? std::string(info->test_suite_name()) + "." + info->name()
                                     : std::string("hair4d");
  for (char& c : name) {
    if (c == '/') c = '_';
  }
  std::string pattern = (fs::temp_directory_path() / ("hair4d-" + name + "-XXXXXX")).string();
  if (::mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
  path_ = pattern;
}

TempDir::~TempDir() {
  if (std::getenv("HAIR4D_KEEP_TEST_DIRS") != nullptr) return;
  std::error_code ec;
  // Tests may remove write permission to provoke errors; give it back first.
  for (fs::recursive_directory_iterator it(path_, ec), end; it != end; it.increment(ec)) {
    fs::permissions(it->path(), fs::perms::owner_all, fs::perm_options::add, ec);
  }
  fs::permissions(path_, fs::perms::owner_all, fs::perm_options::add, ec);
  fs::remove_all(path_, ec);
}

std::string Hair4dBinary() {
  const char* binary = std::getenv("HAIR4D_BINARY");
  if (binary != nullptr) return binary;
#ifdef HAIR4D_BINARY_PATH
  return HAIR4D_BINARY_PATH;
#else
  return "hair4d";
#endif
}

CommandResult RunCommand(const std::string& command) {
  CommandResult result;
  std::FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return result;
  std::array<char, 4096> buffer;
  size_t n;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) {
    result.output.append(buffer.data(), n);
  }
  const int status = ::pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return result;
}

std::string Hair4d(const std::string& args) { return Hair4dBinary() + " " + args; }

void ExpectError(const CommandResult& r, const std::string& must_contain) {
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("error: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(must_contain), std::string::npos)
      << "message should contain '" << must_contain << "':\n"
      << r.output;
  EXPECT_EQ(r.output.find("terminate called"), std::string::npos) << r.output;
}

}  // namespace hair4d::testing
