#pragma once
// Where an output came from: the program's version and build, the command
// line, and when and where it ran. summary.json, the effective settings and
// the GLB's generator field carry it.
#include <string>

namespace seamesh {

struct Provenance {
  std::string version;         // the project's version, "0.1.0"
  std::string git_commit;      // of the source tree when the build was configured; "unknown" outside git
  std::string command_line;    // as typed, each word quoted where the shell would need it
  std::string start_time_utc;  // ISO 8601, when the process recorded its command line
  std::string host;
  unsigned cpus = 0;
};

// Called once by main(); before it, the command line is empty.
void record_command_line(int argc, const char* const* argv);
const Provenance& provenance();
// "seamesh 0.1.0 (abc123def456)".
std::string generator_name();

}  // namespace seamesh
