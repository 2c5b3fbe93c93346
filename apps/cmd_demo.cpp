// dkvins demo: the README's main job. Simulates a stereo+IMU sequence (no download) and
// runs stereo+IMU VIO on it, printing the ATE against the simulator's ground truth.
#include <filesystem>
#include <iostream>

#include "command_registry.h"
#include "run_common.h"
#include "sim/euroc_writer.h"
#include "sim/sim_options.h"

namespace dkvins::app {
namespace {
struct DemoArgs {
  std::string out = "out/demo";
  std::string config = "configs/euroc/stereo_imu.yaml";
  double duration = 20.0;
  unsigned seed = 1;
};

CommandRegistrar reg("demo", [](CLI::App& app) -> std::function<int()> {
  auto* cmd = app.add_subcommand("demo", "Simulate a sequence and run stereo+IMU VIO on it (prints the ATE)");
  auto a = std::make_shared<DemoArgs>();
  cmd->add_option("--out", a->out, "working folder")->capture_default_str();
  cmd->add_option("--config", a->config, "VIO config (built-in stereo+IMU defaults if the file is absent)")
      ->capture_default_str();
  cmd->add_option("--duration", a->duration, "simulated seconds")->capture_default_str();
  cmd->add_option("--seed", a->seed, "simulation seed")->capture_default_str();
  return [a] {
    namespace fs = std::filesystem;
    const std::string seq = a->out + "/sim_easy";
    sim::SimOptions so;
    so.trajectory = sim::TrajectoryKind::kEasy;
    so.duration_s = a->duration;
    so.seed = a->seed;
    so.progress = !Globals().quiet;
    std::cout << "dkvins demo: simulating " << a->duration << " s of the 'easy' sequence into " << seq << "\n";
    fs::remove_all(seq);
    sim::WriteEurocSequence(so, seq);
    pipeline::SystemConfig config;
    if (fs::exists(a->config)) {
      config = pipeline::SystemConfig::LoadFile(a->config);
    } else {
      // Outside the repository: the defaults are stereo+IMU; loop closure on as in the shipped config.
      config.loop.enabled = true;
      std::cout << "  (config " << a->config << " not found: built-in stereo+IMU defaults with loop closure)\n";
    }
    RunRequest req;
    req.dataset = seq;
    req.config_path = fs::exists(a->config) ? a->config : "";
    req.out_dir = a->out + "/run";
    req.gt_path = seq + "/mav0/state_groundtruth_estimate0/data.csv";
    req.overwrite = true;  // the demo's own folder: a second demo replaces the first
    return RunAndReport(req, config);
  };
});
}  // namespace
}  // namespace dkvins::app
