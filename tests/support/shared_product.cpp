#include "support/shared_product.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <fstream>
#include <stdexcept>

#include "support/test_paths.h"

namespace dkvins::test {
namespace fs = std::filesystem;

namespace {

// Caches of other (older) builds of this executable, unused for an hour: removed.
void RemoveStaleCaches(const fs::path& root, const std::string& cache_name) {
  std::error_code ec;
  const auto now = fs::file_time_type::clock::now();
  const std::string prefix = cache_name + ".";
  for (const auto& e : fs::directory_iterator(root.parent_path(), ec)) {
    const std::string n = e.path().filename().string();
    // Cache folders only ("<cache_name>.<size>-<mtime>"), not the tests' scratch folders.
    if (n.rfind(prefix, 0) != 0 || n.size() <= prefix.size() ||
        !std::isdigit(static_cast<unsigned char>(n[prefix.size()])) || e.path() == root)
      continue;
    const auto t = fs::last_write_time(e.path(), ec);
    if (!ec && now - t > std::chrono::hours(1)) fs::remove_all(e.path(), ec);
  }
}

// Holds an exclusive flock for its lifetime.
class FileLock {
 public:
  explicit FileLock(const fs::path& path) : fd_(::open(path.c_str(), O_CREAT | O_RDWR, 0644)) {
    if (fd_ < 0) throw std::runtime_error("cannot open lock file " + path.string());
    ::flock(fd_, LOCK_EX);
  }
  ~FileLock() {
    ::flock(fd_, LOCK_UN);
    ::close(fd_);
  }
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;

 private:
  int fd_;
};

}  // namespace

fs::path SharedProductRoot(const std::string& cache_name) {
  struct stat st{};
  std::string key = "nokey";
  if (::stat("/proc/self/exe", &st) == 0)
    key = std::to_string(st.st_size) + "-" + std::to_string(st.st_mtim.tv_sec) + "." +
          std::to_string(st.st_mtim.tv_nsec);
  return BinaryDir() / "test_scratch" / (cache_name + "." + key);
}

fs::path SharedProduct(const std::string& cache_name, const std::string& name,
                       const std::function<void(const fs::path&)>& build) {
  const fs::path root = SharedProductRoot(cache_name), dir = root / name, done = root / (name + ".done");
  if (!fs::exists(root)) {
    fs::create_directories(root);
    RemoveStaleCaches(root, cache_name);
  }
  FileLock lock(root / (name + ".lock"));
  if (!fs::exists(done)) {
    fs::remove_all(dir);
    fs::create_directories(dir);
    try {
      build(dir);
    } catch (...) {
      std::error_code ec;
      fs::remove_all(dir, ec);
      throw;
    }
    std::ofstream(done.string()) << "ok\n";
  }
  return dir;
}

}  // namespace dkvins::test
