// Problems found in input data: collected (and logged) instead of crashing.
#pragma once
#include <string>
#include <vector>

namespace dkvins {

struct Diagnostic {
  enum class Severity { kWarning, kError };
  Severity severity = Severity::kWarning;
  std::string file;
  int line = 0;  // 1-based; 0 when not tied to a line
  std::string message;
  std::string ToString() const;  // "file:line: warning: message"
};

class Diagnostics {
 public:
  void Warn(const std::string& file, int line, const std::string& message);
  void Error(const std::string& file, int line, const std::string& message);
  const std::vector<Diagnostic>& items() const { return items_; }
  int NumWarnings() const;
  int NumErrors() const;
  // True if some item's message contains the text (for tests and callers).
  bool Contains(const std::string& text) const;

 private:
  std::vector<Diagnostic> items_;
};

}  // namespace dkvins
