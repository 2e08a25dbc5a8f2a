#include "interrupt.h"

#include <csignal>

#include "command.h"
#include "seamesh/core/error.h"
#include "seamesh/core/output_commit.h"

namespace seamesh::cli {
namespace {

std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler needs a lock-free flag");

extern "C" void seamesh_cli_stop_signal(int) {
  if (g_stop.exchange(true)) exit_when_no_commit(kExitInterrupted);
}

}  // namespace

StopOnSignal::StopOnSignal() {
  g_stop = false;
  std::signal(SIGINT, seamesh_cli_stop_signal);
  std::signal(SIGTERM, seamesh_cli_stop_signal);
}

StopOnSignal::~StopOnSignal() {
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
}

std::atomic<bool>* stop_flag() { return &g_stop; }

void throw_if_stopped(const std::string& command) {
  if (g_stop.load()) throw Interrupted(command + ": interrupted; nothing was written to the output folder");
}

}  // namespace seamesh::cli
