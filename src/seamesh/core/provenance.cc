#include "seamesh/core/provenance.h"

#include <unistd.h>

#include <ctime>
#include <thread>

#ifndef SEAMESH_VERSION
#define SEAMESH_VERSION "unknown"
#endif
#ifndef SEAMESH_GIT_COMMIT
#define SEAMESH_GIT_COMMIT "unknown"
#endif

namespace seamesh {
namespace {

Provenance make_base() {
  Provenance p;
  p.version = SEAMESH_VERSION;
  p.git_commit = SEAMESH_GIT_COMMIT;
  char host[256] = {0};
  if (gethostname(host, sizeof(host) - 1) == 0) p.host = host;
  p.cpus = std::thread::hardware_concurrency();
  return p;
}

Provenance& state() {
  static Provenance p = make_base();
  return p;
}

// A word as a POSIX shell reads it back: single-quoted unless plainly safe.
std::string shell_word(const std::string& w) {
  if (!w.empty() && w.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-./:=,+@%") ==
                        std::string::npos)
    return w;
  std::string out = "'";
  for (char c : w) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

}  // namespace

void record_command_line(int argc, const char* const* argv) {
  Provenance& p = state();
  p.command_line.clear();
  for (int i = 0; i < argc; ++i) p.command_line += (i ? " " : "") + shell_word(argv[i]);
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", &tm);
  p.start_time_utc = buf;
}

const Provenance& provenance() { return state(); }

std::string generator_name() { return "seamesh " + state().version + " (" + state().git_commit + ")"; }

}  // namespace seamesh
