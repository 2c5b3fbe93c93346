#include "pipeline/run_control.h"

namespace dkvins::pipeline {

std::string ToString(StopReason r) {
  switch (r) {
    case StopReason::kEndOfData: return "end_of_data";
    case StopReason::kMaxFrames: return "max_frames";
    case StopReason::kUntil: return "until";
    case StopReason::kMaxSeconds: return "max_seconds";
    case StopReason::kSignal: return "signal";
  }
  return "?";
}

RunControl::RunControl(const StopOptions& options, int max_frames) : options_(options), max_frames_(max_frames) {
  Start();
}

void RunControl::Start() { start_ = std::chrono::steady_clock::now(); }

bool RunControl::StopBeforeRead(int frames_read) {
  if (options_.token && options_.token->stop_requested()) {
    signal_ = options_.token->signal();
    Stop(StopReason::kSignal);
    return true;
  }
  if (options_.max_seconds > 0 &&
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count() >= options_.max_seconds) {
    Stop(StopReason::kMaxSeconds);
    return true;
  }
  if (max_frames_ > 0 && frames_read >= max_frames_) {
    Stop(StopReason::kMaxFrames);
    return true;
  }
  return false;
}

bool RunControl::StopAt(Timestamp t) {
  if (!have_first_) {
    have_first_ = true;
    first_t_ = t;
  }
  if (options_.until_s < 0) return false;
  if (t - first_t_ <= FromSeconds(options_.until_s)) return false;
  Stop(StopReason::kUntil);
  return true;
}

}  // namespace dkvins::pipeline
