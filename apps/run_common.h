// Shared by `dkvins run` and `dkvins demo`: run VIO on a dataset and report the ATE.
#pragma once
#include <string>

#include "pipeline/system_config.h"
#include "pipeline/vio_runner.h"

namespace dkvins::app {

struct RunRequest {
  std::string dataset, config_path, out_dir, gt_path;
  bool deterministic = false;
  bool progress = true;
  int max_frames = -1;
  std::string save_map, load_map;  // loop-closure map files ("" = none)
  pipeline::StopOptions stop;      // early stop (signals, --max-seconds, --until)
  bool stream_trajectory = true;
  double realtime_rate = 0;        // --realtime: > 0
};

// Prints a short summary (and the ATE when gt_path is set); returns the exit status.
int RunAndReport(const RunRequest& req, const pipeline::SystemConfig& config);

}  // namespace dkvins::app
