#include <iostream>

#include "command_registry.h"

namespace dkvins::app {
namespace {
CommandRegistrar reg("version", [](CLI::App& app) -> std::function<int()> {
  app.add_subcommand("version", "Print the dkvins version");
  return [] {
    std::cout << "dkvins 0.1.0\n";
    return 0;
  };
});
}  // namespace
}  // namespace dkvins::app
