// `hair4d report OUT`: one HTML page of an output folder, OUT/report/index.html, with its
// figures and pictures beside it, for a web browser (pipeline/run_report.h).
#pragma once

#include "apps/command.h"

namespace hair4d::apps {

void AddReportCommand(CLI::App& root, CommandRun* run);

}  // namespace hair4d::apps
