// Subcommands of the dkvins CLI register themselves here, one file per command (cmd_*.cpp).
#pragma once
#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace dkvins::app {

// Setup adds the subcommand to the app and returns a runner invoked when it was chosen.
// The runner returns the process exit status.
using CommandSetup = std::function<std::function<int()>(CLI::App& app)>;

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

}  // namespace dkvins::app
