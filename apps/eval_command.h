// `hair4d eval`: scores a reconstruction against a synthetic capture's ground truth.
#pragma once

#include "apps/command.h"

namespace hair4d::apps {

void AddEvalCommand(CLI::App& root, CommandRun* run);

}  // namespace hair4d::apps
