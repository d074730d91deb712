// `hair4d reconstruct`: per-frame depth and orientation maps and meshes.
#pragma once

#include "apps/command.h"

namespace hair4d::apps {

void AddReconstructCommand(CLI::App& root, CommandRun* run);

}  // namespace hair4d::apps
