#include "core/diagnostics.h"

#include <fmt/format.h>

#include "core/log.h"

namespace dkvins {

std::string Diagnostic::ToString() const {
  const char* sev = severity == Severity::kError ? "error" : "warning";
  if (line > 0) return fmt::format("{}:{}: {}: {}", file, line, sev, message);
  return fmt::format("{}: {}: {}", file, sev, message);
}

void Diagnostics::Warn(const std::string& file, int line, const std::string& message) {
  items_.push_back({Diagnostic::Severity::kWarning, file, line, message});
  spdlog::warn("{}", items_.back().ToString());
}

void Diagnostics::Error(const std::string& file, int line, const std::string& message) {
  items_.push_back({Diagnostic::Severity::kError, file, line, message});
  spdlog::error("{}", items_.back().ToString());
}

int Diagnostics::NumWarnings() const {
  int n = 0;
  for (const auto& d : items_) n += d.severity == Diagnostic::Severity::kWarning;
  return n;
}

int Diagnostics::NumErrors() const { return static_cast<int>(items_.size()) - NumWarnings(); }

bool Diagnostics::Contains(const std::string& text) const {
  for (const auto& d : items_)
    if (d.ToString().find(text) != std::string::npos) return true;
  return false;
}

}  // namespace dkvins
