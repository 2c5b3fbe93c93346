// A TUM trajectory written pose by pose while a run goes, so that a run that dies (SIGKILL, a
// power cut, out of memory) leaves the poses it had estimated.
//
// The file gets the same header and lines as WriteTumTrajectory. Each pose line goes to the
// kernel in one write(2) as it is added: a killed process loses no line it added and leaves no
// half line. The file is fdatasync'ed once per `sync_period_s` while there is something new (and
// by Close() once more), so a power cut loses at most the last second:
//   kBackground: by a background thread, so the sync (milliseconds on a busy disk) never stalls
//                the caller; for processes that run several threads anyway.
//   kInline:     by Add() when the period has passed; starts no thread. A single-threaded process
//                (--deterministic runs) stays single-threaded: glibc's single-thread fast paths
//                (malloc without atomics) are lost once a second thread exists, which cost 5 % user
//                CPU in a deterministic stereo+IMU run even for an idle thread (measured).
// Unlike the atomic writers the file
// exists (incomplete) under its final name while the run goes; a write that fails (disk full)
// removes it, so the file never ends in half a line.
#pragma once
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>

#include "core/trajectory.h"

namespace dkvins::io {

class TumStreamWriter {
 public:
  enum class SyncMode { kBackground, kInline };
  // Creates (truncates) `path` and writes the header; throws DataError naming the path.
  explicit TumStreamWriter(const std::string& path, double sync_period_s = 1.0,
                           SyncMode mode = SyncMode::kBackground);
  ~TumStreamWriter();
  TumStreamWriter(const TumStreamWriter&) = delete;
  TumStreamWriter& operator=(const TumStreamWriter&) = delete;

  // Appends one pose; throws DataError when the write fails (disk full), after removing the file.
  void Add(const StampedPose& pose);
  // Syncs and closes (idempotent); throws DataError (and removes the file) when that fails.
  void Close();
  const std::string& path() const { return path_; }
  int syncs() const { return syncs_; }  // fdatasync calls so far (tests)

 private:
  void WriteAll(const std::string& text);
  void StopSyncer();
  [[noreturn]] void Fail(const std::string& why);
  std::string path_;
  int fd_ = -1;
  std::atomic<bool> dirty_{false};  // written since the last sync
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stopping_ = false;
  std::thread syncer_;
  std::atomic<int> syncs_{0};
  std::chrono::steady_clock::duration period_{};
  std::chrono::steady_clock::time_point last_sync_;  // kInline
};

}  // namespace dkvins::io
