// Runs front-end + estimator over a frame source and writes the outputs:
//   OUT/trajectory.tum  latest estimate of every frame (body in world, TUM)
//   OUT/keyframes.tum   final keyframe poses
//   OUT/stats.json      per-stage times (mean, median, p99, max), counts, peak memory
//   OUT/trajectory_loop.tum  loop-corrected trajectory (when loop closure runs: config
//                       `loop.enabled` and a vocabulary), in the map frame
// Threaded: the front-end (image loading + tracking) and the estimator run in two threads
// joined by a bounded queue. Deterministic: one thread, iteration-bounded solver, so two
// runs give identical files.
#pragma once
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "core/trajectory.h"
#include "pipeline/frame_source.h"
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
};

struct RunResult {
  Trajectory trajectory;        // every frame with an estimate
  Trajectory keyframes;
  Trajectory trajectory_loop;   // loop-corrected (empty without loop closure)
  nlohmann::json stats;
};

RunResult RunVio(FrameSource& source, const SystemConfig& config, const RunOptions& options);

}  // namespace dkvins::pipeline
