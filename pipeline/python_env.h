// The Python that runs hair4d's helper scripts (scripts/*.py) and the packages they need,
// pinned in scripts/requirements.txt and installed by scripts/setup.sh into a virtual
// environment: <repo>/.venv, or $HAIR4D_VENV. The source tree's path is compiled in
// (HAIR4D_SOURCE_DIR), so the built hair4d finds its scripts and that environment.
#pragma once

#include <filesystem>
#include <string>

#include "core/util/subprocess.h"

namespace hair4d {

// <repo>/<relative>.
std::filesystem::path SourcePath(const std::filesystem::path& relative);

// The interpreter to use: `explicit_python` when non-empty, else $HAIR4D_PYTHON, else the
// virtual environment's bin/python3 when it exists ($HAIR4D_VENV, else <repo>/.venv), else
// "python3" from PATH.
std::string FindPython(const std::string& explicit_python);

// True when `python` runs and imports `module` (e.g. "pxr.Usd").
bool PythonHasModule(const std::string& python, const std::string& module);

// The line of scripts/requirements.txt that pins `package`, e.g. "usd-core==24.11".
// IoError naming the file when it cannot be read, FormatError when it pins no such package.
std::string PinnedRequirement(const std::string& package);

// Throws IoError naming `python` when it does not run, or when it cannot import `module`;
// then the reason says how to get `package` there: scripts/setup.sh, or
// `<python> -m pip install <pinned requirement>`.
void RequirePythonModule(const std::string& python, const std::string& module,
                         const std::string& package);

// Why a helper script failed, for an error naming the script: its last line
// "error: <subject>: <reason>" without "error: ", else its exit code and the end of its output.
std::string ScriptFailure(const ProcessResult& result);

}  // namespace hair4d
