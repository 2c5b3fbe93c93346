// dkvins run: VIO on an EuRoC folder (images) or a feature-track csv log.
#include "command_registry.h"
#include "run_common.h"

namespace dkvins::app {
namespace {
CommandRegistrar reg("run", [](CLI::App& app) -> std::function<int()> {
  auto* cmd = app.add_subcommand("run", "Run visual-inertial odometry on a dataset");
  auto req = std::make_shared<RunRequest>();
  auto no_progress = std::make_shared<bool>(false);
  cmd->add_option("--dataset", req->dataset, "EuRoC ASL folder (with mav0/) or feature-track .csv")->required();
  cmd->add_option("--config", req->config_path, "YAML config, e.g. configs/euroc/stereo_imu.yaml")->required();
  cmd->add_option("--out", req->out_dir, "output folder")->required();
  cmd->add_option("--gt", req->gt_path, "ground truth (TUM or EuRoC csv): print the ATE");
  cmd->add_flag("--deterministic", req->deterministic, "single thread, iteration-bounded solver: identical runs");
  cmd->add_option("--max-frames", req->max_frames, "stop after N frames");
  cmd->add_flag("--no-progress", *no_progress, "no progress output (same as --quiet without hiding info lines)");
  cmd->add_flag("--overwrite", req->overwrite, "--out may hold an earlier run: replace it");
  cmd->add_option("--save-map", req->save_map, "write the loop-closure map (keyframes, descriptors, pose graph) to FILE");
  cmd->add_option("--load-map", req->load_map, "localize against a saved map: outputs in that map's frame")
      ->check(CLI::ExistingFile);
  return [req, no_progress] {
    req->progress = !*no_progress;
    return RunAndReport(*req, pipeline::SystemConfig::LoadFile(req->config_path));
  };
});
}  // namespace
}  // namespace dkvins::app
