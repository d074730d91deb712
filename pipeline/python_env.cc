#include "pipeline/python_env.h"

#include <cstdlib>
#include <sstream>
#include <vector>

#include "core/util/error.h"
#include "core/util/file_util.h"
#include "core/util/subprocess.h"

#ifndef HAIR4D_SOURCE_DIR
#error "HAIR4D_SOURCE_DIR must name the source tree (pipeline/CMakeLists.txt defines it)"
#endif

namespace hair4d {
namespace fs = std::filesystem;

namespace {

std::string Environment(const char* name) {
  const char* value = std::getenv(name);
  return value != nullptr ? value : "";
}

fs::path VenvPython() {
  const std::string venv = Environment("HAIR4D_VENV");
  return (venv.empty() ? SourcePath(".venv") : fs::path(venv)) / "bin" / "python3";
}

std::string Trim(const std::string& text) {
  const size_t begin = text.find_first_not_of(" \t\r");
  if (begin == std::string::npos) return "";
  return text.substr(begin, text.find_last_not_of(" \t\r") - begin + 1);
}

}  // namespace

fs::path SourcePath(const fs::path& relative) { return fs::path(HAIR4D_SOURCE_DIR) / relative; }

std::string FindPython(const std::string& explicit_python) {
  if (!explicit_python.empty()) return explicit_python;
  const std::string from_environment = Environment("HAIR4D_PYTHON");
  if (!from_environment.empty()) return from_environment;
  const fs::path venv_python = VenvPython();
  if (fs::exists(venv_python)) return venv_python.string();
  return "python3";
}

bool PythonHasModule(const std::string& python, const std::string& module) {
  try {
    return RunProcess({python, "-c", "import " + module}).exit_code == 0;
  } catch (const IoError&) {
    return false;  // it does not run
  }
}

std::string PinnedRequirement(const std::string& package) {
  const fs::path path = SourcePath("scripts/requirements.txt");
  std::istringstream lines(ReadFile(path));
  for (std::string line; std::getline(lines, line);) {
    line = Trim(line.substr(0, line.find('#')));
    if (line.rfind(package + "==", 0) == 0) return line;
  }
  throw FormatError(path.string(),
                    "pins no version of " + package + " (a line " + package + "==VERSION)");
}

void RequirePythonModule(const std::string& python, const std::string& module,
                         const std::string& package) {
  // IoError naming `python` when it does not run at all.
  if (RunProcess({python, "-c", "import " + module}).exit_code == 0) return;
  throw IoError(python, "cannot import " + module + " (Python package " + package +
                            "); install it with scripts/setup.sh, or " + python +
                            " -m pip install " + PinnedRequirement(package));
}

std::string ScriptFailure(const ProcessResult& result) {
  std::istringstream lines(result.output);
  std::string error_line;
  std::vector<std::string> tail;
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("error: ", 0) == 0) error_line = line.substr(7);
    tail.push_back(line);
    if (tail.size() > 12) tail.erase(tail.begin());
  }
  if (!error_line.empty()) return error_line;
  std::string text = "failed with exit code " + std::to_string(result.exit_code);
  for (const std::string& line : tail) text += "\n  " + line;
  return text;
}

}  // namespace hair4d
