// `hair4d track` (coherent mesh sequence from a reconstruction) and `hair4d run`
// (reconstruct and track in one streaming pass).
#pragma once

#include "apps/command.h"

namespace hair4d::apps {

void AddTrackCommand(CLI::App& root, CommandRun* run);
void AddRunCommand(CLI::App& root, CommandRun* run);

}  // namespace hair4d::apps
