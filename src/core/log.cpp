#include "core/log.h"

#include "core/error.h"

namespace dkvins {
void SetLogLevel(const std::string& level) {
  const auto lvl = spdlog::level::from_str(level);
  if (lvl == spdlog::level::off && level != "off")
    throw ConfigError("unknown log level '" + level + "' (expected trace, debug, info, warn, error, off)");
  spdlog::set_level(lvl);
}
}  // namespace dkvins
