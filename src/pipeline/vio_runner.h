// Runs front-end + estimator over a frame source and writes the outputs:
//   OUT/trajectory.tum  latest estimate of every frame (body in world, TUM)
//   OUT/keyframes.tum   final keyframe poses
//   OUT/stats.json      per-stage times (mean, median, p99, max), counts, peak memory, and how
//                       the run ended: interrupted, stop_reason, signal, last_frame_t
//   OUT/trajectory_loop.tum  loop-corrected trajectory (when loop closure runs: config
//                       `loop.enabled` and a vocabulary), in the map frame
// Streamed: trajectory.tum is written pose by pose while the run goes (one write per pose,
// fdatasync'ed once a second by a background thread: io/tum_stream_writer.h), so a killed run
// (SIGKILL: every pose; power cut: every pose older than ~1 s) leaves its poses; at the end it is
// rewritten atomically with the same content.
// Optional (config `output:`, pipeline/output_options.h), final: OUT/state.csv (every frame's
// state and standard deviations, io/trajectory_io.h) and OUT/landmarks.ply (the final map's
// landmarks, pipeline/landmark_map.h).
// Final: keyframes.tum, trajectory_loop.tum and stats.json are written once at the end through
// NAME.tmp + rename, so they exist complete or not at all.
// A run that starts removes the FINAL files of an earlier run in OUT: a trajectory.tum without
// stats.json is the trace of a run that was killed.
// Early stops (RunOptions::stop: SIGINT/SIGTERM, --max-seconds, --until; see run_control.h) end
// the run the clean way: the source stops reading, queued frames are estimated, and every output
// is written as for a complete run of the frames read.
// Threaded: the front-end (image loading + tracking) and the estimator run in two threads
// joined by a bounded queue. Deterministic: one thread, iteration-bounded solver, so two
// runs give identical files.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/trajectory.h"
#include "io/landmark_ply.h"
#include "io/trajectory_io.h"
#include "pipeline/frame_source.h"
#include "pipeline/run_observer.h"
#include "pipeline/run_control.h"
#include "pipeline/run_stats.h"
#include "pipeline/system_config.h"

namespace dkvins::pipeline {

struct RunOptions {
  std::string out_dir;          // empty: write nothing
  bool deterministic = false;
  bool progress = false;        // progress on stderr (ProgressReporter: frames, fps, ETA)
  int max_frames = -1;          // stop after this many frames (-1: all)
  std::string save_map;         // write the loop-closure map here at the end ("" = no)
  std::string load_map;         // localize against this map (its frame becomes the output frame)
  nlohmann::json run_info;      // copied into stats.json as "run" (command line, config, build, ...)
  StopOptions stop;             // early stop: signals, wall-clock and data-time bounds
  bool stream_trajectory = true;  // stream OUT/trajectory.tum while running (off: only at the end)
  double realtime_rate = 0;     // > 0: real-time playback at this rate (realtime_pacer.h); threaded only
  RunObserver* observer = nullptr;  // live view of the run (run_observer.h), e.g. the browser viewer
};

// Time spent on one frame read from the source (skipped and dropped frames included).
struct FrameTiming {
  Timestamp t = 0;
  bool tracked = false;       // the front-end ran on it
  double tracking_ms = 0;     // front-end (0 when not tracked)
  double estimator_ms = 0;    // estimator and bookkeeping of the consumer
  FrontendTiming frontend;    // the front-end's split of tracking_ms (core/feature_frame.h)
};

struct RunResult {
  std::vector<FrameTiming> frame_timing;  // one per frame, in order
  Trajectory trajectory;        // every frame with an estimate
  Trajectory keyframes;
  Trajectory trajectory_loop;   // loop-corrected (empty without loop closure)
  std::vector<io::StateCsvRow> states;   // every trajectory frame's state (output.state_csv only)
  std::vector<io::ColoredPoint> landmarks;  // the final map's landmarks (output.landmarks_ply only)
  RunStats stats;                       // OUT/stats.json is ToJson(stats)
};

RunResult RunVio(FrameSource& source, const SystemConfig& config, const RunOptions& options);

}  // namespace dkvins::pipeline
