#include "io/tum_stream_writer.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>

#include <fmt/format.h>

#include "core/error.h"
#include "io/trajectory_io.h"

namespace dkvins::io {

TumStreamWriter::TumStreamWriter(const std::string& path, double sync_period_s, SyncMode mode) : path_(path) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw DataError(fmt::format("{}: cannot write: {}", path, std::strerror(errno)));
  period_ = std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(sync_period_s));
  last_sync_ = std::chrono::steady_clock::now();
  WriteAll(kTumHeaderLine);  // on failure Fail() closes and removes the file
  if (mode == SyncMode::kInline) return;
  const int fd = fd_;  // stays open until the syncer is joined
  syncer_ = std::thread([this, fd] {
    std::unique_lock<std::mutex> lock(mutex_);
    while (!wake_.wait_for(lock, period_, [&] { return stopping_; })) {
      if (dirty_.exchange(false)) {
        lock.unlock();
        ::fdatasync(fd);  // best effort here; Close() syncs once more and checks
        ++syncs_;
        lock.lock();
      }
    }
  });
}

TumStreamWriter::~TumStreamWriter() {
  StopSyncer();
  if (fd_ >= 0) ::close(fd_);  // no sync, no throw: Close() is the checked path
}

void TumStreamWriter::StopSyncer() {
  if (!syncer_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  syncer_.join();
}

void TumStreamWriter::WriteAll(const std::string& text) {
  const char* p = text.data();
  size_t left = text.size();
  while (left > 0) {
    const ssize_t n = ::write(fd_, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) Fail(n < 0 ? std::strerror(errno) : "no progress");
    p += n;
    left -= static_cast<size_t>(n);
  }
  dirty_ = true;
}

void TumStreamWriter::Fail(const std::string& why) {
  // A file that could not be written completely (disk full) is removed: a file under the final
  // name holds whole lines only, and a failed run leaves no trajectory that looks usable.
  StopSyncer();
  ::close(fd_);
  fd_ = -1;
  ::unlink(path_.c_str());
  throw DataError(fmt::format("{}: write failed: {}", path_, why));
}

void TumStreamWriter::Add(const StampedPose& pose) {
  if (fd_ < 0) throw DataError(path_ + ": stream already closed");
  WriteAll(FormatTumLine(pose));
  if (syncer_.joinable()) return;  // kBackground
  const auto now = std::chrono::steady_clock::now();
  if (now - last_sync_ < period_) return;
  last_sync_ = now;
  dirty_ = false;
  ::fdatasync(fd_);  // best effort here; Close() syncs once more and checks
  ++syncs_;
}

void TumStreamWriter::Close() {
  if (fd_ < 0) return;
  StopSyncer();
  if (::fdatasync(fd_) != 0 && errno != EINVAL) Fail(std::strerror(errno));  // EINVAL: no sync there
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) {
    ::unlink(path_.c_str());
    throw DataError(fmt::format("{}: write failed: {}", path_, std::strerror(errno)));
  }
}

}  // namespace dkvins::io
