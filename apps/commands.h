// One declaration per subcommand; commands.cc adds them all.
#pragma once

#include "apps/command.h"

namespace hair4d::apps {

void AddAllCommands(CLI::App& root, CommandRun* run);

}  // namespace hair4d::apps
