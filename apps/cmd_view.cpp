// dkvins view OUT: the browser viewer for a finished run (time slider, ground truth, error
// colouring, OUT/map.ply), served until Ctrl-C (exit 0).
#include <iostream>

#include "command_registry.h"
#include "core/stop_token.h"
#include "run_common.h"
#include "viewer/offline_run.h"
#include "viewer/viewer_server.h"

namespace dkvins::app {
namespace {
CommandRegistrar reg("view", [](CLI::App& app) -> std::function<int()> {
  auto* cmd = app.add_subcommand("view", "Browse a finished run in a browser (trajectory, ground truth, map)");
  auto run = std::make_shared<viewer::OfflineRunOptions>();
  auto opts = std::make_shared<viewer::ViewerOptions>();
  auto seconds = std::make_shared<double>(0);
  cmd->add_option("out", run->out_dir, "the --out folder of a `dkvins run`")->required();
  cmd->add_option("--dataset", run->dataset_dir,
                  "EuRoC folder of the run: its images and ground truth (default: stats.json's run.dataset)");
  cmd->add_option("--gt", run->gt_path, "ground truth (TUM or EuRoC csv; default: the dataset's)");
  cmd->add_option("--port", opts->port, "TCP port (0: any free one)")->capture_default_str();
  cmd->add_option("--bind", opts->bind,
                  "address to listen on; the default serves this machine only (no authentication: use SSH port "
                  "forwarding)")
      ->capture_default_str();
  cmd->add_option("--max-seconds", *seconds, "stop serving after S seconds (default: until Ctrl-C)");
  return [run, opts, seconds] {
    auto loaded = viewer::OfflineRun::Load(*run);
    viewer::ViewerServer server(*opts, loaded);
    server.Start();
    std::cout << "viewer: " << server.url() << " (" << run->out_dir << "; Ctrl-C stops)\n" << std::flush;
    InstallStopSignalHandlers();
    WaitForStopOr([] { return false; }, &ProcessStopToken(), *seconds);
    return kExitOk;
  };
});
}  // namespace
}  // namespace dkvins::app
