#include "apps/commands.h"

#include "apps/synth_command.h"

#include "apps/calibrate_command.h"

namespace hair4d::apps {

void AddAllCommands(CLI::App& root, CommandRun* run) {
  AddSynthCommand(root, run);
  AddCalibrateCommand(root, run);
}

}  // namespace hair4d::apps
