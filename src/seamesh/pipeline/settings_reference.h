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

// Whether `key` means something to seamesh: a declared key, a deprecated
// one, ORB-SLAM3's Camera1.* spelling of a camera key, or an ORB-SLAM key
// that seamesh knowingly ignores (Viewer.*, IMU.*, Camera.type, ...).
bool is_known_key(const std::string& key);

// The declared key nearest to `key` in edit distance ("did you mean").
std::string closest_key(const std::string& key);

// The keys of `s` that `command` did not read. An unknown key is a warning
// naming the file and the nearest declared key; a key of another command
// (known, unused here) is listed at debug level only.
void report_unused_keys(const Settings& s, const std::string& command);

// --set KEY=VALUE. Throws Error naming --set (and the nearest key) when the
// argument is malformed or KEY is unknown.
void apply_set_override(Settings& s, const std::string& key_value);

}  // namespace seamesh
