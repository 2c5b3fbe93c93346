// Fuzz inputs that readers take as files: one scratch folder per process, files rewritten
// for every input.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>

namespace dkvins::fuzz {

// <tmp>/dkvins-fuzz-<pid>/<relative>, parent folders created.
std::string ScratchPath(const std::string& relative);
void WriteFile(const std::string& path, const std::uint8_t* data, size_t size);
void WriteFile(const std::string& path, const std::string& text);

}  // namespace dkvins::fuzz
