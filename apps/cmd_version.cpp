// dkvins version (same as `dkvins --version`).
#include <iostream>

#include "build_info.h"
#include "command_registry.h"

namespace dkvins::app {

std::string VersionString() {
  return std::string("dkvins ") + DKVINS_VERSION + " (commit " + DKVINS_GIT_COMMIT + ", " +
         (std::string(DKVINS_BUILD_TYPE).empty() ? "no build type" : DKVINS_BUILD_TYPE) + ")";
}

namespace {
CommandRegistrar reg("version", [](CLI::App& app) -> std::function<int()> {
  app.add_subcommand("version", "Print the dkvins version and commit");
  return [] {
    std::cout << VersionString() << "\n";
    return kExitOk;
  };
});
}  // namespace
}  // namespace dkvins::app
