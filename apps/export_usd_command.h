// `hair4d export-usd OUT`: the strands of an output folder (OUT/strands/strands_NNNNNN.vtp)
// as one USD stage, OUT/strands/strands.usd, for Blender (pipeline/strands_usd.h).
#pragma once

#include "apps/command.h"

namespace hair4d::apps {

void AddExportUsdCommand(CLI::App& root, CommandRun* run);

}  // namespace hair4d::apps
