#include "pipeline/python_env.h"

#include <gtest/gtest.h>
#include <stdlib.h>

#include <fstream>
#include <optional>
#include <string>

#include "core/util/error.h"
#include "tests/support/temp_dir.h"
#include "tests/support/thrown.h"

namespace hair4d {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;
using testing::Thrown;

// Sets (or with nullopt unsets) an environment variable for the scope, then restores it.
class ScopedEnvironment {
 public:
  ScopedEnvironment(const char* name, const std::optional<std::string>& value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    Set(value);
  }
  ~ScopedEnvironment() { Set(old_); }

 private:
  void Set(const std::optional<std::string>& value) {
    if (value) {
      ::setenv(name_, value->c_str(), 1);
    } else {
      ::unsetenv(name_);
    }
  }
  const char* name_;
  std::optional<std::string> old_;
};

TEST(FindPython, ExplicitThenEnvironmentThenVenvThenPath) {
  TempDir dir;
  const fs::path venv_python = dir / "venv" / "bin" / "python3";
  fs::create_directories(venv_python.parent_path());
  std::ofstream(venv_python) << "";
  const ScopedEnvironment venv("HAIR4D_VENV", (dir / "venv").string());
  {
    const ScopedEnvironment python("HAIR4D_PYTHON", "/opt/python/bin/python3");
    EXPECT_EQ(FindPython("/usr/bin/python3.11"), "/usr/bin/python3.11");
    EXPECT_EQ(FindPython(""), "/opt/python/bin/python3");
  }
  const ScopedEnvironment python("HAIR4D_PYTHON", std::nullopt);
  EXPECT_EQ(FindPython(""), venv_python.string());
  const ScopedEnvironment empty_venv("HAIR4D_VENV", (dir / "none").string());
  EXPECT_EQ(FindPython(""), "python3");
}

TEST(FindPython, DefaultVenvIsTheSourceTreesDotVenv) {
  const ScopedEnvironment python("HAIR4D_PYTHON", std::nullopt);
  const ScopedEnvironment venv("HAIR4D_VENV", std::nullopt);
  const fs::path venv_python = SourcePath(".venv/bin/python3");
  EXPECT_EQ(FindPython(""), fs::exists(venv_python) ? venv_python.string() : "python3");
  EXPECT_TRUE(fs::exists(SourcePath("scripts/setup.sh")));
}

TEST(PythonHasModule, TrueOnlyForAnImportableModuleOfARunningPython) {
  EXPECT_TRUE(PythonHasModule("python3", "json"));
  EXPECT_FALSE(PythonHasModule("python3", "hair4d_no_such_module"));
  EXPECT_FALSE(PythonHasModule("/nonexistent/python3", "json"));
}

TEST(PinnedRequirement, ExactPinOfRequirementsTxtOrFormatError) {
  EXPECT_EQ(PinnedRequirement("usd-core").rfind("usd-core==", 0), 0u);
  EXPECT_EQ(Thrown<FormatError>([] { PinnedRequirement("no-such-package"); }),
            SourcePath("scripts/requirements.txt").string() +
                ": pins no version of no-such-package (a line no-such-package==VERSION)");
}

TEST(RequirePythonModule, MissingModuleSaysHowToInstallThePinnedPackage) {
  EXPECT_NO_THROW(RequirePythonModule("python3", "json", "usd-core"));
  EXPECT_EQ(
      Thrown<IoError>([] { RequirePythonModule("python3", "hair4d_no_such_module", "usd-core"); }),
      "python3: cannot import hair4d_no_such_module (Python package usd-core); install "
      "it with scripts/setup.sh, or python3 -m pip install " +
          PinnedRequirement("usd-core"));
}

}  // namespace
}  // namespace hair4d
