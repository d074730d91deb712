#include "apps/commands.h"

namespace hair4d::apps {

void AddAllCommands(CLI::App& root, CommandRun* run) {
  (void)root;
  (void)run;
}

}  // namespace hair4d::apps
