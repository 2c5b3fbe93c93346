// dkvins help [subcommand]: the same text as `dkvins --help` / `dkvins SUBCOMMAND --help`.
#include <iostream>

#include "command_registry.h"
#include "core/error.h"

namespace dkvins::app {
namespace {
CommandRegistrar reg("help", [](CLI::App& app) -> std::function<int()> {
  auto* cmd = app.add_subcommand("help", "Show the help of dkvins or of one subcommand");
  auto topic = std::make_shared<std::vector<std::string>>();
  cmd->add_option("subcommand", *topic, "subcommand (and sub-subcommand), e.g. `run` or `vocab build`");
  return [&app, topic]() -> int {
    CLI::App* target = &app;
    for (const auto& name : *topic) {
      CLI::App* sub = nullptr;
      try {
        sub = target->get_subcommand(name);
      } catch (const CLI::OptionNotFound&) {
      }
      if (!sub || name == "help")
        throw ConfigError("help: no subcommand '" + name + "' (`dkvins --help` lists them)");
      target = sub;
    }
    std::cout << target->help();
    return kExitOk;
  };
});
}  // namespace
}  // namespace dkvins::app
