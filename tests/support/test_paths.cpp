#include "support/test_paths.h"

#include <cstdlib>

namespace dkvins::test {
namespace fs = std::filesystem;

static fs::path FromEnv(const char* var, const char* fallback) {
  const char* v = std::getenv(var);
  return fs::path(v && *v ? v : fallback);
}

fs::path SourceDir() { return FromEnv("DKVINS_SOURCE_DIR", DKVINS_DEFAULT_SOURCE_DIR); }
fs::path BinaryDir() { return FromEnv("DKVINS_BINARY_DIR", DKVINS_DEFAULT_BINARY_DIR); }

fs::path SharedDir() {
  const char* v = std::getenv("DKVINS_SHARED_DIR");
  fs::path p = v && *v ? fs::path(v) : SourceDir() / ".." / "shared";
  std::error_code ec;
  if (!fs::is_directory(p, ec)) return {};
  return fs::weakly_canonical(p, ec);
}

fs::path ScratchDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = info ? std::string(info->test_suite_name()) + "." + info->name() : "scratch";
  for (char& c : name)
    if (c == '/') c = '_';
  fs::path p = BinaryDir() / "test_scratch" / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

}  // namespace dkvins::test
