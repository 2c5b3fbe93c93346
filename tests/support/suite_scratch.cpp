#include "support/suite_scratch.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

#include "support/test_paths.h"

namespace dkvins::test {
namespace fs = std::filesystem;

namespace {
std::string ExecutableStamp() {
  std::error_code ec;
  const auto t = fs::last_write_time("/proc/self/exe", ec);
  return std::to_string(t.time_since_epoch().count());
}

struct FileLock {
  explicit FileLock(const fs::path& p) : fd(open(p.c_str(), O_CREAT | O_RDWR, 0644)) {
    if (fd >= 0) flock(fd, LOCK_EX);
  }
  ~FileLock() {
    if (fd >= 0) {
      flock(fd, LOCK_UN);
      close(fd);
    }
  }
  int fd;
};
}  // namespace

fs::path SuiteScratchDir(const std::string& name, const std::function<void(const fs::path&)>& make) {
  const fs::path root = BinaryDir() / "test_scratch";
  fs::create_directories(root);
  const fs::path dir = root / name, marker = root / (name + ".complete");
  FileLock lock(root / (name + ".lock"));
  std::stringstream current;
  current << std::ifstream(marker).rdbuf();
  if (current.str() != ExecutableStamp()) {
    fs::remove(marker);
    fs::remove_all(dir);
    fs::create_directories(dir);
    make(dir);
    std::ofstream(marker) << ExecutableStamp();
  }
  return dir;
}

}  // namespace dkvins::test
