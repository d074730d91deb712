// Subcommands of the hair4d executable. Each Add*Command registers its options
// on `root` and, when chosen on the command line, stores its work in `run`.
// The work returns the process exit code; errors are thrown as hair4d::Error
// and printed by main().
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace hair4d::apps {

using CommandRun = std::function<int()>;

}  // namespace hair4d::apps
