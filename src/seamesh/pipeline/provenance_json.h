#pragma once
// The "provenance" block of every summary.json (run, track, map): version,
// build commit, command line, start time, machine and the settings source.
#include <nlohmann/json.hpp>
#include <string>

namespace seamesh {

nlohmann::json provenance_json(const std::string& settings_source);

}  // namespace seamesh
