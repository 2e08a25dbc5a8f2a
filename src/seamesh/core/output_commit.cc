#include "seamesh/core/output_commit.h"

#include <atomic>
#include <cstdlib>

namespace seamesh {
namespace {

// Bits 0-15: commits in progress; bit 16: an exit is requested; its code in bits 17+.
std::atomic<unsigned> g_state{0};
constexpr unsigned kExit = 1u << 16;

[[noreturn]] void exit_with(unsigned state) { std::_Exit(static_cast<int>(state >> 17)); }

}  // namespace

static_assert(std::atomic<unsigned>::is_always_lock_free, "the signal handler needs a lock-free atomic");

OutputCommit::OutputCommit() {
  const unsigned before = g_state.fetch_add(1);
  if (before & kExit) exit_with(before);
}

OutputCommit::~OutputCommit() {
  const unsigned before = g_state.fetch_sub(1);
  if ((before & kExit) && (before & 0xFFFFu) == 1) exit_with(before);
}

void exit_when_no_commit(int code) {
  const unsigned request = kExit | (static_cast<unsigned>(code & 0x7FFF) << 17);
  unsigned before = g_state.load();
  do {
    if (before & kExit) return;  // already requested: the first code stands
  } while (!g_state.compare_exchange_weak(before, before | request));
  if ((before & 0xFFFFu) == 0) exit_with(before | request);
}

}  // namespace seamesh
