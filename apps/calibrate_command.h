// `hair4d calibrate`: a rig.json from checkerboard streams (one image folder or
// video per camera), refined by bundle adjustment, with a calibration report.
#pragma once

#include "apps/command.h"

namespace hair4d::apps {

void AddCalibrateCommand(CLI::App& root, CommandRun* run);

}  // namespace hair4d::apps
