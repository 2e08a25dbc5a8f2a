#pragma once
// Subcommand registration. Each cmd_*.cc file registers its subcommands with
// a static Registrar, so stages add commands without touching main.cc.
#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace seamesh::cli {

using Registration = std::function<void(CLI::App& app)>;

struct Registrar {
  Registrar(int order, Registration r);
};

// Called by main(): registers every subcommand, ordered by `order`.
void register_all(CLI::App& app);

// The `eval` parent command that several files add subcommands to (ate,
// rpe, image, map): created by the first caller, found by the others.
CLI::App* eval_subcommand(CLI::App& app);

// Exit codes of every command (README, `seamesh --help`): 0 done, 1 bad
// input (a file, a setting, a frame or the command line itself), 2 an
// internal error (a bug), 130 interrupted (SIGINT or SIGTERM).
constexpr int kExitUserError = 1;
constexpr int kExitInternalError = 2;
constexpr int kExitInterrupted = 130;

// Thrown by a subcommand callback to exit with `code` after printing nothing more.
struct ExitRequest {
  int code;
};

}  // namespace seamesh::cli
