// `hair4d masks`: hair masks for a capture that has none, from a clean
// background plate per camera (core/masks/plate_mask.h), written in the
// capture's mask layout (<capture>/masks/<cam>/<frame:06d>.png, 255 = hair) so
// that `hair4d reconstruct` and `hair4d run` use them, or to --out for a look.
// With --eval, the masks are scored against ground-truth masks with the
// tri-state measure of core/masks/mask_eval.h (false-positive and
// false-negative rates, quality), printed and written to masks.json.
#pragma once

#include "apps/command.h"

namespace hair4d::apps {

void AddMasksCommand(CLI::App& root, CommandRun* run);

}  // namespace hair4d::apps
