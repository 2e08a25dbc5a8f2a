// `seamesh settings`: every settings key with its default, range, unit and
// meaning (from each stage's declaration), and a check of a settings file.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <iostream>
#include <memory>

#include "command.h"
#include "seamesh/core/settings.h"
#include "seamesh/pipeline/settings_reference.h"

namespace seamesh::cli {
namespace {

struct SettingsArgs {
  bool defaults = false, markdown = false;
  std::string check;
};

const Registrar kRegistrar(90, [](CLI::App& app) {
  auto a = std::make_shared<SettingsArgs>();
  CLI::App* c = app.add_subcommand("settings", "Print every settings key with its default, or check a settings file");
  auto* d = c->add_flag("--defaults", a->defaults,
                        "Print every key at its default as a commented %YAML:1.0 file (required camera keys "
                        "commented out); it reads back with --settings");
  auto* m = c->add_flag("--markdown", a->markdown, "Print the reference as Markdown tables (the README's)");
  auto* k = c->add_option("--check", a->check,
                          "Read FILE as `run` would and report its first bad key and every key no stage reads");
  d->excludes(m)->excludes(k);
  m->excludes(k);
  c->callback([a] {
    if (!a->check.empty()) {
      const Settings s = Settings::load(a->check);
      check_all_settings(s);
      const auto unused = s.unused_keys();
      report_unused_keys(s, "settings --check");
      std::cout << fmt::format("settings '{}': every key is valid ({} not read by any stage)\n", a->check,
                               unused.size());
      return;
    }
    const auto sections = settings_reference();
    std::cout << (a->markdown ? options_markdown(sections) : options_yaml(sections));
  });
});

}  // namespace
}  // namespace seamesh::cli
