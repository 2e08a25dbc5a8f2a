#pragma once
// Ctrl-C and SIGTERM for the commands that take long and write a dataset or
// a folder of files (run, synth, degrade, enhance, render). While a
// StopOnSignal lives, the first signal sets stop_flag(): the command stops
// at its next frame (throw_if_stopped throws Interrupted), removes its
// temporary folder, leaves --out as it was (run writes what it has), and
// exits 130. A second signal exits at once, or right after a set of outputs
// being moved into place (seamesh/core/output_commit.h).
#include <atomic>
#include <string>

namespace seamesh::cli {

class StopOnSignal {
 public:
  StopOnSignal();   // clears the flag and installs the handlers
  ~StopOnSignal();  // restores the default handlers
  StopOnSignal(const StopOnSignal&) = delete;
  StopOnSignal& operator=(const StopOnSignal&) = delete;
};

// Set by the first SIGINT or SIGTERM while a StopOnSignal lives.
std::atomic<bool>* stop_flag();

// Throws Interrupted ("COMMAND: interrupted ...") when a stop was asked for.
void throw_if_stopped(const std::string& command);

}  // namespace seamesh::cli
