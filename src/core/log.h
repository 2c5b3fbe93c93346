// Logging through spdlog. Library code logs; it never exits the process.
#pragma once
#include <spdlog/spdlog.h>

namespace dkvins {
// Sets the global level from a name: trace, debug, info, warn, error, off.
void SetLogLevel(const std::string& level);
}  // namespace dkvins
