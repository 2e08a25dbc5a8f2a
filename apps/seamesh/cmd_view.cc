// `seamesh view DIR [--port P] [--static OUT]`: shows an output folder of
// `seamesh run` in the browser (three.js viewer embedded in this binary).
#include <spdlog/spdlog.h>

#include <csignal>
#include <iostream>

#include "command.h"
#include "seamesh/core/error.h"
#include "seamesh/report/viewer_server.h"
#include "seamesh/report/viewer_site.h"

namespace seamesh::cli {
namespace {

ViewerServer* g_server = nullptr;

extern "C" void on_stop_signal(int) {
  if (g_server) g_server->stop();
}

struct ViewArgs {
  std::string dir;
  int port = 0;
  std::string static_out;
};

void run_view(const ViewArgs& a) {
  if (!a.static_out.empty()) {
    write_static_viewer(a.dir, a.static_out);
    std::cout << "static viewer written to " << a.static_out << "\n"
              << "open " << a.static_out << "/index.html in a browser, or serve that folder with any static server\n";
    return;
  }
  ViewerServerOptions options;
  options.data_dir = a.dir;
  options.port = a.port;
  ViewerServer server(options);
  g_server = &server;
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  // The URL on its own line, flushed, so scripts (and the browser test) can read it.
  std::cout << "seamesh viewer for " << a.dir << " at " << server.url() << "\n"
            << "press Ctrl-C to stop" << std::endl;
  server.run();
  g_server = nullptr;
  std::cout << "viewer stopped" << std::endl;
}

const Registrar kRegistrar(80, [](CLI::App& app) {
  auto args = std::make_shared<ViewArgs>();
  CLI::App* cmd = app.add_subcommand("view", "Show an output folder in the browser (local web server or static folder)");
  cmd->add_option("dir", args->dir, "Output folder of `seamesh run`")->required()->check(CLI::ExistingDirectory);
  cmd->add_option("--port", args->port, "Port on 127.0.0.1 (default: a free port)")->check(CLI::Range(0, 65535));
  cmd->add_option("--static", args->static_out,
                  "Write a self-contained viewer folder here instead of serving (opens from file://)");
  cmd->callback([args] { run_view(*args); });
});

}  // namespace
}  // namespace seamesh::cli
