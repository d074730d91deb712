// `hair4d strands`: hair strands with lasting ids over an existing output folder.
#pragma once

#include <string>

#include "apps/command.h"
#include "pipeline/strand_pass.h"

namespace hair4d::apps {

void AddStrandsCommand(CLI::App& root, CommandRun* run);

// The lines `strands` and `run` print about the strands they wrote.
void PrintStrandSummary(const std::string& out, const StrandPassReport& report);

}  // namespace hair4d::apps
