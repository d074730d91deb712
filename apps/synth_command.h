// `hair4d synth`: renders a synthetic capture (rig, colour streams, hair masks
// and ground truth) with data/synth. See data/synth/capture_writer.h for the
// layout of what it writes.
#pragma once

#include "apps/command.h"

namespace hair4d::apps {

void AddSynthCommand(CLI::App& root, CommandRun* run);

}  // namespace hair4d::apps
