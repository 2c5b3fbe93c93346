// What a test needs to check the words of an error and to write small input files.
#pragma once
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "core/error.h"

namespace dkvins::test {

// The message of the E (default: any dkvins error) that f throws; "" when it throws none.
template <class E = Error>
std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  return "";
}

// Writes text to p and returns p as a string (for the reader under test).
inline std::string WriteFile(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p) << text;
  return p.string();
}

}  // namespace dkvins::test
