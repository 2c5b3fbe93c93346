#include "pipeline/realtime_pacer.h"

#include <algorithm>
#include <thread>

namespace dkvins::pipeline {

RealtimePacer::Clock::time_point RealtimePacer::Due(Timestamp t) const {
  return start_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(ToSeconds(t - first_t_) / rate_));
}

bool RealtimePacer::Admit(Timestamp t, const StopToken* stop) {
  if (!started_) {
    started_ = true;
    start_ = Clock::now();
    first_t_ = prev_t_ = t;
    return true;
  }
  const Timestamp interval = std::max<Timestamp>(t - prev_t_, 0);
  prev_t_ = t;
  const Clock::time_point due = Due(t);
  // Sleep in slices so that a stop request is seen even at very slow rates.
  for (auto now = Clock::now(); now < due; now = Clock::now()) {
    if (stop && stop->stop_requested()) return true;
    std::this_thread::sleep_until(std::min(due, now + std::chrono::milliseconds(20)));
  }
  return Clock::now() < Due(t + interval);
}

}  // namespace dkvins::pipeline
