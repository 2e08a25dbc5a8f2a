#pragma once
// Every settings key of the system, gathered from each stage's declaration,
// in the order the README documents them. `seamesh settings` prints it; the
// README's settings reference is generated from it (tested).
#include <string>
#include <vector>

#include "seamesh/core/option_table.h"
#include "seamesh/core/settings.h"

namespace seamesh {

std::vector<OptionSection> settings_reference();

// Reads every stage's options from `s` (the camera only when its keys are
// there), as a run would: throws SettingsError naming the first bad key.
void check_all_settings(const Settings& s);

}  // namespace seamesh
