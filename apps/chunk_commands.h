// Subcommands for running one take in chunks of frames (workflow/Snakefile runs them):
//   info      the capture's frame count, cameras, size and frame rate as JSON
//   template  the tracking template of one frame, shared by every chunk (--template)
//   merge     chunk output folders joined into one output folder
#pragma once

#include "apps/command.h"

namespace hair4d::apps {

void AddInfoCommand(CLI::App& root, CommandRun* run);
void AddTemplateCommand(CLI::App& root, CommandRun* run);
void AddMergeCommand(CLI::App& root, CommandRun* run);

}  // namespace hair4d::apps
