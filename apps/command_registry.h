// Subcommands of the dkvins CLI register themselves here, one file per command (cmd_*.cpp).
#pragma once
#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace dkvins::app {

// Setup adds the subcommand to the app and returns a runner invoked when it was chosen.
// The runner returns the process exit status (kExitOk, kExitRunFailed, kExitBadInput).
using CommandSetup = std::function<std::function<int()>(CLI::App& app)>;

// Documented exit codes (README "Exit codes").
constexpr int kExitOk = 0;         // done
constexpr int kExitRunFailed = 1;  // the run itself failed (e.g. too few poses to evaluate)
constexpr int kExitBadInput = 2;   // bad input or usage; one `dkvins: error:` line says what

struct Command {
  std::string name;
  CommandSetup setup;
};

std::vector<Command>& Commands();

struct CommandRegistrar {
  CommandRegistrar(std::string name, CommandSetup setup) {
    Commands().push_back({std::move(name), std::move(setup)});
  }
};

// Options every subcommand accepts, before or after its name (`dkvins run ... --quiet`).
struct GlobalOptions {
  std::string log_level = "info";
  bool quiet = false;              // no progress output, warnings and errors only
  std::vector<std::string> argv;   // the command line, for stats.json
};
GlobalOptions& Globals();

// "dkvins 0.1.0 (commit abc123, Release)"
std::string VersionString();

}  // namespace dkvins::app
