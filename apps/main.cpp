// dkvins: one CLI with subcommands (see `dkvins --help`).
#include <malloc.h>

#include <algorithm>
#include <iostream>
#include <map>

#include <spdlog/sinks/stdout_color_sinks.h>

#include "command_registry.h"
#include "core/error.h"
#include "core/log.h"

namespace dkvins::app {
std::vector<Command>& Commands() {
  static std::vector<Command> commands;
  return commands;
}
}  // namespace dkvins::app

int main(int argc, char** argv) {
  using namespace dkvins::app;
  // The estimator rebuilds large solver buffers every frame; keep freed memory in the heap
  // instead of returning it to the OS (and faulting it back in) each time.
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  // Log lines (info, warnings about damaged input) go to stderr; stdout carries results only.
  spdlog::set_default_logger(spdlog::stderr_color_mt("dkvins"));
  CLI::App app{"dkvins: deep visual-inertial SLAM"};
  app.require_subcommand(1);
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, off");

  auto& cmds = Commands();
  std::sort(cmds.begin(), cmds.end(), [](const Command& a, const Command& b) { return a.name < b.name; });
  std::map<std::string, std::function<int()>> runners;
  for (auto& c : cmds) runners[c.name] = c.setup(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    dkvins::SetLogLevel(log_level);
    for (auto* sub : app.get_subcommands())
      if (runners.count(sub->get_name())) return runners[sub->get_name()]();
  } catch (const dkvins::Error& e) {
    std::cerr << "dkvins: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "dkvins: unexpected error: " << e.what() << "\n";
    return 3;
  }
  return 1;
}
