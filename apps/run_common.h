// Shared by `dkvins run` and `dkvins demo`: run VIO on a dataset and report the ATE.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "core/trajectory.h"
#include "pipeline/bag_frame_source.h"
#include "pipeline/system_config.h"
#include "pipeline/vio_runner.h"
#include "viewer/viewer_server.h"

namespace dkvins::app {

struct RunRequest {
  std::string dataset, config_path, out_dir, gt_path;
  bool deterministic = false;
  bool progress = true;
  bool overwrite = false;  // --out may hold an earlier run: replace it (its stale files are removed)
  int max_frames = -1;
  std::string save_map, load_map;  // loop-closure map files ("" = none)
  pipeline::StopOptions stop;      // early stop (signals, --max-seconds, --until)
  bool stream_trajectory = true;
  double realtime_rate = 0;        // --realtime: > 0
  pipeline::BagSourceOptions bag;  // --topics, --calib: for a .bag dataset
  bool viewer = false;             // --viewer: serve the browser viewer while the run goes
  bool viewer_hold = false;        // --viewer-hold: keep serving after the run until Ctrl-C
  double viewer_wait_s = 0;        // --viewer-wait S: start the run once a page is connected (at most S s)
  viewer::ViewerOptions viewer_options;  // --viewer-port, --viewer-bind
};

// Files a run writes into --out; one of them there means the folder holds an earlier run.
const std::vector<std::string>& RunOutputFiles();

// Refuses (ConfigError) an --out folder that holds an earlier run unless overwrite is set.
void CheckOutputFolder(const std::string& out_dir, bool overwrite);

// Reads the ground truth and checks that it overlaps the first `max_frames` frames of an EuRoC
// or bag source in time (before the run, so a wrong file does not waste it). ConfigError/DataError naming it.
Trajectory ReadCheckedGroundTruth(const std::string& gt_path, const pipeline::FrameSource& source, int max_frames);

// Sleeps until done(), a stop request on `token` (may be null) or timeout_s seconds (<= 0: none).
void WaitForStopOr(const std::function<bool()>& done, const StopToken* token, double timeout_s);

// Prints a short summary (and the ATE when gt_path is set); returns the exit status.
int RunAndReport(const RunRequest& req, const pipeline::SystemConfig& config);

}  // namespace dkvins::app
