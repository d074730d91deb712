#include "apps/commands.h"

#include "apps/calibrate_command.h"
#include "apps/chunk_commands.h"
#include "apps/eval_command.h"
#include "apps/export_usd_command.h"
#include "apps/head_command.h"
#include "apps/masks_command.h"
#include "apps/reconstruct_command.h"
#include "apps/report_command.h"
#include "apps/strands_command.h"
#include "apps/synth_command.h"
#include "apps/track_command.h"

namespace hair4d::apps {

void AddAllCommands(CLI::App& root, CommandRun* run) {
  AddSynthCommand(root, run);
  AddCalibrateCommand(root, run);
  AddMasksCommand(root, run);
  AddReconstructCommand(root, run);
  AddTrackCommand(root, run);
  AddRunCommand(root, run);
  AddInfoCommand(root, run);
  AddTemplateCommand(root, run);
  AddMergeCommand(root, run);
  AddStrandsCommand(root, run);
  AddHeadCommand(root, run);
  AddEvalCommand(root, run);
  AddExportUsdCommand(root, run);
  AddReportCommand(root, run);
}

}  // namespace hair4d::apps
