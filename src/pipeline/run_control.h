// When a VIO run stops before its data ends, and what it tells stats.json about it.
//
// Stops are checked by the frame source's reader before each frame, so the source stops reading
// and the frames already queued are finished (their poses are written as in a full run):
//   * signal      the StopToken was set (SIGINT / SIGTERM through InstallStopSignalHandlers)
//   * max_seconds wall-clock time since the run loop started reached `max_seconds`
//   * until       a frame later than `until_s` seconds of data after the first frame was read
//                 (it is not processed)
//   * max_frames  `max_frames` frames were read
// `signal` and `max_seconds` interrupt the run: loop closure finishes the keyframe it is on and
// abandons the rest, and stats.json says "interrupted": true. `until` and `max_frames` bound the
// data: the run ends exactly as a run over that prefix of the sequence (deterministic).
#pragma once
#include <atomic>
#include <chrono>
#include <string>

#include <nlohmann/json.hpp>

#include "core/stop_token.h"
#include "core/time.h"

namespace dkvins::pipeline {

struct StopOptions {
  const StopToken* token = nullptr;  // e.g. &ProcessStopToken(); null: no signal stop
  double max_seconds = 0.0;          // wall clock; <= 0: none
  double until_s = -1.0;             // data time after the first frame; < 0: none
};

enum class StopReason { kEndOfData, kMaxFrames, kUntil, kMaxSeconds, kSignal };
std::string ToString(StopReason r);

class RunControl {
 public:
  RunControl(const StopOptions& options, int max_frames);
  // Starts the wall clock of max_seconds.
  void Start();
  // Before reading frame number `frames_read` (0-based): true when the source must stop.
  bool StopBeforeRead(int frames_read);
  // With each frame's time once read: true when it is past `until` (the run then stops).
  bool StopAt(Timestamp t);
  // Call after the reader stopped (or from the reader's thread).
  StopReason reason() const { return reason_.load(std::memory_order_acquire); }
  // Stopped by a signal or the wall clock: work in flight may be abandoned.
  bool interrupted() const { return reason() == StopReason::kSignal || reason() == StopReason::kMaxSeconds; }
  int signal() const { return signal_; }

 private:
  void Stop(StopReason r) { reason_.store(r, std::memory_order_release); }
  StopOptions options_;
  int max_frames_;
  std::chrono::steady_clock::time_point start_;
  bool have_first_ = false;
  Timestamp first_t_ = 0;
  int signal_ = 0;
  std::atomic<StopReason> reason_{StopReason::kEndOfData};
};

}  // namespace dkvins::pipeline
