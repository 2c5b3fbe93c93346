// stats.json of a run: counts, per-stage time summaries, memory, how the run ended, loop closure
// and calibration. The one writer of that JSON (RunResult::stats).
#pragma once
#include <optional>
#include <vector>

#include <nlohmann/json.hpp>

#include "backend/estimator.h"
#include "loop/loop_closer.h"
#include "pipeline/run_control.h"
#include "pipeline/system_config.h"
#include "pipeline/vio_runner.h"

namespace dkvins::pipeline {

// What the runner counted and timed, beside the estimator's own statistics.
struct RunCounters {
  int frames = 0;             // read from the source, skipped and dropped ones included
  int frames_skipped = 0;
  int queued_at_stop = 0;     // tracked but not yet estimated when the reader stopped
  double wall_s = 0;
  std::optional<Timestamp> last_frame_t;
  bool streamed = false;      // trajectory.tum streamed while running
  std::vector<double> stream_ms;  // each streamed write
  double realtime_rate = 0;   // --realtime rate (0: off)
  int realtime_dropped = 0;
  std::vector<double> latency_ms;  // --realtime: frame due -> pose out
  int loop_abandoned = 0;     // interrupted: keyframes loop closure dropped
  double loop_finish_s = 0;
};

// closer: null when loop closure is off.
nlohmann::json RunStatsJson(const RunResult& result, const RunCounters& counters, const backend::EstimatorStats& st,
                            const RunControl& control, const loop::LoopCloser* closer, const SystemConfig& config,
                            const RunOptions& options);

}  // namespace dkvins::pipeline
