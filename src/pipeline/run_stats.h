// What a run counted and timed (RunResult::stats), typed, and stats.json, its one JSON form:
// counts, per-stage time summaries, memory, how the run ended, loop closure and calibration.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "backend/estimator.h"
#include "loop/loop_closer.h"
#include "pipeline/run_control.h"
#include "pipeline/stage_stats.h"
#include "pipeline/system_config.h"

namespace dkvins::pipeline {

struct RunResult;
struct RunOptions;
struct FrameTiming;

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

// Per-stage time summaries: tracking over the tracked frames, the rest over every frame;
// per-frame total = tracking + estimator time of that frame.
struct RunTiming {
  TimingSummary tracking, preintegration, optimization, marginalization, estimator_per_frame, total_per_frame;
  std::optional<TimingSummary> state_covariance;  // state.csv only
  // The matching front-ends' split of tracking (absent for KLT, which reports none).
  std::optional<TimingSummary> frontend_extract, frontend_match, frontend_geometry;
};

struct RunStats {
  std::string mode;           // sensor mode
  RunCounters counters;
  int frames_with_estimate = 0;
  int keyframes = 0;
  backend::EstimatorStats estimator;  // resets, initialization, per-stage times, calibration
  RunTiming timing;
  double real_time_factor = 0;  // sequence time / wall time
  double peak_memory_mib = 0;
  bool deterministic = false;
  bool interrupted = false;
  StopReason stop_reason = StopReason::kEndOfData;
  int signal = 0;
  std::optional<loop::LoopStats> loop;  // loop closure on
  std::optional<Timestamp> first_map_link_t;
  int frames_with_loop_estimate = 0;
  nlohmann::json run_info;  // RunOptions::run_info, with the scales this run used in its config
};

// closer: null when loop closure is off.
RunStats MakeRunStats(const RunResult& result, const RunCounters& counters, const backend::EstimatorStats& st,
                      const RunControl& control, const loop::LoopCloser* closer, const SystemConfig& config,
                      const RunOptions& options);
nlohmann::json ToJson(const RunStats& s);  // stats.json

}  // namespace dkvins::pipeline
