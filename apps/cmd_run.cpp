// dkvins run: VIO on an EuRoC folder (images), a ROS bag or a feature-track csv log.
// SIGINT / SIGTERM, --max-seconds and --until stop the run cleanly (outputs written as for a
// complete run; see pipeline/run_control.h); after a signal the exit status is 128 + signal.
#include "command_registry.h"
#include "core/error.h"
#include "core/stop_token.h"
#include "io/rosbag/bag_reader.h"
#include "io/rosbag/message_bag.h"
#include "run_common.h"

namespace dkvins::app {
namespace {
CommandRegistrar reg("run", [](CLI::App& app) -> std::function<int()> {
  auto* cmd = app.add_subcommand("run", "Run visual-inertial odometry on a dataset");
  auto req = std::make_shared<RunRequest>();
  auto no_progress = std::make_shared<bool>(false);
  auto no_stream = std::make_shared<bool>(false);
  auto realtime = std::make_shared<bool>(false);
  auto rate = std::make_shared<double>(1.0);
  auto state_csv = std::make_shared<bool>(false);
  auto landmarks_ply = std::make_shared<bool>(false);
  cmd->add_option("--dataset", req->dataset, "EuRoC ASL folder (with mav0/), ROS bag (.bag) or feature-track .csv")
      ->required();
  auto topics = std::make_shared<std::vector<std::string>>();
  cmd->add_option("--topics", *topics,
                  "bag: image topic(s) cam0[,cam1] and IMU topic, comma-separated (default: the Kalibr "
                  "files' rostopic, else /cam0/image_raw,/cam1/image_raw,/imu0)")
      ->delimiter(',');
  cmd->add_option("--calib", req->bag.calib,
                  "bag or EuRoC folder: Kalibr camchain.yaml, Basalt calib.json, or a folder with cam0/sensor.yaml "
                  "[cam1/sensor.yaml] [imu0/sensor.yaml] (default: the folder's sensor.yaml files; EuRoC's "
                  "calibration for an EuRoC bag)");
  cmd->add_option("--imu", req->bag.imu_calib, "Kalibr imu.yaml (with --calib camchain.yaml)");
  cmd->add_option("--config", req->config_path, "YAML config, e.g. configs/euroc/stereo_imu.yaml")->required();
  cmd->add_option("--out", req->out_dir, "output folder")->required();
  cmd->add_option("--gt", req->gt_path, "ground truth (TUM or EuRoC csv): print the ATE");
  cmd->add_flag("--deterministic", req->deterministic, "single thread, iteration-bounded solver: identical runs");
  cmd->add_option("--max-frames", req->max_frames, "stop after N frames");
  cmd->add_flag("--no-progress", *no_progress, "no progress output (same as --quiet without hiding info lines)");
  cmd->add_flag("--overwrite", req->overwrite, "--out may hold an earlier run: replace it");
  cmd->add_option("--max-seconds", req->stop.max_seconds,
                  "stop cleanly after S seconds of wall-clock time (as Ctrl-C, stats.json: interrupted)");
  cmd->add_option("--until", req->stop.until_s,
                  "stop cleanly after T seconds of data, counted from the first frame (a data bound: "
                  "the same outputs as a run over that prefix)");
  cmd->add_flag("--realtime", *realtime,
                "real-time playback: frames at the dataset clock, dropped when the system is behind; stats.json "
                "reports drops and latency (camera time to pose out)");
  cmd->add_option("--rate", *rate, "--realtime: playback speed (2 = twice the dataset clock)")->capture_default_str();
  cmd->add_flag("--no-stream", *no_stream, "write trajectory.tum only at the end, not pose by pose (benchmarks)");
  cmd->add_flag("--state-csv", *state_csv,
                "also write OUT/state.csv: every frame's position, orientation, velocity, biases and their "
                "standard deviations (config output.state_csv; costs the sliding window a covariance per frame)");
  cmd->add_flag("--landmarks-ply", *landmarks_ply,
                "also write OUT/landmarks.ply: the final map's landmarks coloured from the images "
                "(config output.landmarks_ply)");
  cmd->add_option("--save-map", req->save_map, "write the loop-closure map (keyframes, descriptors, pose graph) to FILE");
  cmd->add_option("--load-map", req->load_map, "localize against a saved map: outputs in that map's frame")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--viewer", req->viewer, "watch the run in a browser: serves the viewer page while it goes");
  cmd->add_option("--viewer-port", req->viewer_options.port, "--viewer: TCP port (0: any free one)")
      ->capture_default_str();
  cmd->add_option("--viewer-bind", req->viewer_options.bind,
                  "--viewer: address to listen on; the default serves this machine only (the viewer has no "
                  "authentication: use SSH port forwarding, or 0.0.0.0 on a trusted network)")
      ->capture_default_str();
  cmd->add_flag("--viewer-hold", req->viewer_hold, "--viewer: keep serving after the run ends, until Ctrl-C");
  cmd->add_option("--viewer-wait", req->viewer_wait_s,
                  "--viewer: start the run once a page is connected, waiting at most S seconds");
  return [cmd, req, no_progress, no_stream, realtime, rate, topics, state_csv, landmarks_ply] {
    req->progress = !*no_progress;
    const bool is_bag = io::IsMessageBagPath(req->dataset);
    if (cmd->count("--topics") && !is_bag)
      throw ConfigError("--topics: only for a ROS bag dataset (--dataset X.bag)");
    const bool is_csv = req->dataset.size() > 4 && req->dataset.substr(req->dataset.size() - 4) == ".csv";
    for (const char* opt : {"--calib", "--imu"})
      if (cmd->count(opt) && is_csv)
        throw ConfigError(std::string(opt) + ": not for a feature-track log (" + req->dataset +
                          " carries its calibration)");
    if (!topics->empty()) req->bag.topics = *topics;
    req->stream_trajectory = !*no_stream;
    if (cmd->count("--rate") && !*realtime) throw ConfigError("--rate: needs --realtime");
    if (*realtime && !(*rate > 0)) throw ConfigError("--rate: must be > 0, got " + std::to_string(*rate));
    if (*realtime) req->realtime_rate = *rate;
    if (cmd->count("--max-seconds") && !(req->stop.max_seconds > 0))
      throw ConfigError("--max-seconds: must be > 0 seconds, got " + std::to_string(req->stop.max_seconds));
    if (cmd->count("--until") && !(req->stop.until_s >= 0))
      throw ConfigError("--until: must be >= 0 seconds after the first frame, got " + std::to_string(req->stop.until_s));
    for (const char* o : {"--viewer-port", "--viewer-bind", "--viewer-hold", "--viewer-wait"})
      if (cmd->count(o) && !req->viewer) throw ConfigError(std::string(o) + ": needs --viewer");
    InstallStopSignalHandlers();
    req->stop.token = &ProcessStopToken();
    pipeline::SystemConfig config = pipeline::SystemConfig::LoadFile(req->config_path);
    config.output.state_csv = config.output.state_csv || *state_csv;
    config.output.landmarks_ply = config.output.landmarks_ply || *landmarks_ply;
    const int status = RunAndReport(*req, config);
    if (const int sig = ProcessStopToken().signal()) return ExitStatusForSignal(sig);
    return status;
  };
});
}  // namespace
}  // namespace dkvins::app
