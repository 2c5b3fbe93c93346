// dkvins: one CLI with subcommands (see `dkvins --help`).
// Exit codes: 0 done, 1 the run failed, 2 bad input or usage; every error is one line on stderr
// starting with `dkvins: error:`.
#include <algorithm>
#include <iostream>
#include <map>

#include <spdlog/sinks/stdout_color_sinks.h>

#include "command_registry.h"
#include "core/error.h"
#include "core/heap_tuning.h"
#include "core/log.h"
#include "learned/omp_wait.h"

namespace dkvins::app {
std::vector<Command>& Commands() {
  static std::vector<Command> commands;
  return commands;
}
GlobalOptions& Globals() {
  static GlobalOptions g;
  return g;
}
}  // namespace dkvins::app

int main(int argc, char** argv) {
  using namespace dkvins::app;
  dkvins::learned::RestartWithPassiveOmpWait(argv);  // before anything else: libgomp is loaded already
  dkvins::KeepFreedMemoryInHeap();
  // Log lines (info, warnings about damaged input) go to stderr; stdout carries results only.
  spdlog::set_default_logger(spdlog::stderr_color_mt("dkvins"));
  GlobalOptions& g = Globals();
  g.argv.assign(argv, argv + argc);
  CLI::App app{"dkvins: deep visual-inertial SLAM (exit codes: 0 done, 1 run failed, 2 bad input or usage)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", VersionString());
  // Subcommands inherit this: options they do not know are matched here, so the global options
  // below work after the subcommand too (`dkvins run ... --log-level warn`).
  app.fallthrough();
  auto* log_opt = app.add_option("--log-level", g.log_level, "trace, debug, info, warn, error, off")
                      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}));
  app.add_flag("--quiet", g.quiet, "No progress output, no info lines (warnings and errors only)");

  auto& cmds = Commands();
  std::sort(cmds.begin(), cmds.end(), [](const Command& a, const Command& b) { return a.name < b.name; });
  std::map<std::string, std::function<int()>> runners;
  for (auto& c : cmds) runners[c.name] = c.setup(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    std::string where, unknown;
    for (const auto& a : app.remaining()) unknown += " " + a;
    for (auto* sub : app.get_subcommands()) {
      where += " " + sub->get_name();
      for (auto* subsub : sub->get_subcommands()) where += " " + subsub->get_name();
    }
    // An unknown option is the real mistake even when a required one is then missing too.
    const std::string what = unknown.empty() ? std::string(e.what()) : "unknown argument(s):" + unknown;
    std::cerr << "dkvins: error: " << what << " (see `dkvins" << (where.empty() ? "" : " help" + where)
              << (where.empty() ? " --help" : "") << "`)\n";
    return kExitBadInput;
  }
  try {
    // A subcommand's own --quiet (sim) counts as the global one.
    for (auto* sub : app.get_subcommands())
      if (auto* q = sub->get_option_no_throw("--quiet"); q && q->count() > 0) g.quiet = true;
    dkvins::SetLogLevel(g.quiet && log_opt->count() == 0 ? "warn" : g.log_level);
    for (auto* sub : app.get_subcommands())
      if (runners.count(sub->get_name())) return runners[sub->get_name()]();
  } catch (const dkvins::Error& e) {
    std::cerr << "dkvins: error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "dkvins: error: the run failed: " << e.what() << "\n";
    return kExitRunFailed;
  }
  return kExitRunFailed;
}
