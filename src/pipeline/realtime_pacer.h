// Real-time playback (`dkvins run --realtime [--rate R]`): frames become available at the
// dataset's clock, scaled by R (2 = twice as fast), as from a live camera. A frame whose
// successor is already due when the reader gets to it is dropped (its IMU is carried to the next
// frame), so a system that is too slow drops frames instead of falling ever further behind.
// Latency is camera time (the wall time the frame became due) to pose out.
#pragma once
#include <chrono>

#include "core/stop_token.h"
#include "core/time.h"

namespace dkvins::pipeline {

class RealtimePacer {
 public:
  using Clock = std::chrono::steady_clock;
  explicit RealtimePacer(double rate) : rate_(rate) {}

  // With each frame read, in order: waits until it is due (returns early once `stop` is
  // requested). Returns false when the frame is to be dropped: the next frame, expected one
  // frame interval later, is already due.
  bool Admit(Timestamp t, const StopToken* stop);
  // Wall time when frame t became due (after the first Admit).
  Clock::time_point Due(Timestamp t) const;
  double rate() const { return rate_; }

 private:
  double rate_;
  bool started_ = false;
  Clock::time_point start_;
  Timestamp first_t_ = 0, prev_t_ = 0;
};

}  // namespace dkvins::pipeline
