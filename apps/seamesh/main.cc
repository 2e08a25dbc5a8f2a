// seamesh: real-time textured mesh mapping of underwater RGB-D sequences.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <iostream>

#include "command.h"
#include "seamesh/core/heap_tuning.h"
#include "seamesh/core/error.h"
#include "seamesh/core/provenance.h"

namespace seamesh::cli {
namespace {
std::vector<std::pair<int, Registration>>& registry() {
  static std::vector<std::pair<int, Registration>> r;
  return r;
}
}  // namespace

Registrar::Registrar(int order, Registration r) { registry().emplace_back(order, std::move(r)); }

CLI::App* eval_subcommand(CLI::App& app) {
  for (CLI::App* sub : app.get_subcommands([](CLI::App* a) { return a->get_name() == "eval"; })) return sub;
  CLI::App* e = app.add_subcommand("eval", "Evaluation: trajectories (ate, rpe), images, maps");
  e->require_subcommand(1);
  return e;
}

void register_all(CLI::App& app) {
  auto& r = registry();
  std::stable_sort(r.begin(), r.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (auto& [order, reg] : r) reg(app);
}

}  // namespace seamesh::cli

int main(int argc, char** argv) {
  seamesh::record_command_line(argc, argv);
  seamesh::keep_frame_buffers_in_heap();
  CLI::App app{"seamesh: photorealistic real-time mesh mapping for underwater RGB-D"};
  app.require_subcommand(1);
  app.footer("Exit status: 0 done, 1 bad input (a file, setting, frame or argument), 2 internal error (a bug), "
             "130 interrupted. The global flags (-v, -q) may stand anywhere on the command line.");
  bool verbose = false, quiet = false;
  app.add_flag("-v,--verbose", verbose, "Debug logging");
  app.add_flag("-q,--quiet", quiet, "Warnings and errors only");
  app.set_version_flag("--version", seamesh::generator_name());
  app.parse_complete_callback([&] {
    spdlog::set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
    spdlog::set_level(verbose ? spdlog::level::debug : quiet ? spdlog::level::warn : spdlog::level::info);
  });
  seamesh::cli::register_all(app);
  // -v / -q after the subcommand (`seamesh run ... -q`) reach the main app.
  for (CLI::App* sub : app.get_subcommands({})) {
    sub->fallthrough();
    for (CLI::App* subsub : sub->get_subcommands({})) subsub->fallthrough();
  }
  // The first word that is not a flag names the command: say so when it is none.
  for (int i = 1; i < argc; ++i) {
    const std::string word = argv[i];
    if (word.empty() || word[0] == '-') continue;
    if (app.get_subcommands([&](CLI::App* a) { return a->get_name() == word; }).empty()) {
      std::string names;
      for (const CLI::App* sub : app.get_subcommands({})) names += (names.empty() ? "" : ", ") + sub->get_name();
      std::cerr << "unknown command '" << word << "'; the commands are: " << names << "\n";
      return seamesh::cli::kExitUserError;
    }
    break;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version are "errors" that exit 0; every real parse error
    // is bad input.
    const int rc = app.exit(e);
    return rc == 0 ? 0 : seamesh::cli::kExitUserError;
  } catch (const seamesh::cli::ExitRequest& e) {
    return e.code;
  } catch (const seamesh::Interrupted& e) {
    spdlog::warn("{}", e.what());
    return seamesh::cli::kExitInterrupted;
  } catch (const seamesh::Error& e) {
    spdlog::error("{}", e.what());
    return seamesh::cli::kExitUserError;
  } catch (const std::exception& e) {
    // Anything that is not a seamesh::Error is a defect: a failed internal
    // check, or a library's exception that should have been turned into a
    // message naming the file, key or frame.
    spdlog::error("internal error: {}", e.what());
    spdlog::error("this is a bug in seamesh, not a problem with your input: please report it with the command "
                  "line and this message");
    return seamesh::cli::kExitInternalError;
  }
  return 0;
}
