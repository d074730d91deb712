// `hair4d head`: the head's pose through the sequence, over an existing output folder.
#pragma once

#include "apps/command.h"

namespace hair4d::apps {

void AddHeadCommand(CLI::App& root, CommandRun* run);

}  // namespace hair4d::apps
