#include "fuzz_files.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>

namespace dkvins::fuzz {

std::string ScratchPath(const std::string& relative) {
  static const std::filesystem::path root =
      std::filesystem::temp_directory_path() / ("dkvins-fuzz-" + std::to_string(getpid()));
  const std::filesystem::path p = root / relative;
  std::filesystem::create_directories(p.parent_path());
  return p.string();
}

void WriteFile(const std::string& path, const std::uint8_t* data, size_t size) {
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();  // the harness itself failed, not the code under test
  if (size && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
}

void WriteFile(const std::string& path, const std::string& text) {
  WriteFile(path, reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
}

}  // namespace dkvins::fuzz
