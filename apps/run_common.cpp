#include "run_common.h"

#include <fmt/format.h>

#include <iostream>

#include "eval/metrics.h"
#include "io/trajectory_io.h"

namespace dkvins::app {

int RunAndReport(const RunRequest& req, const pipeline::SystemConfig& config) {
  auto source = pipeline::OpenFrameSource(req.dataset);
  pipeline::RunOptions ro;
  ro.out_dir = req.out_dir;
  ro.deterministic = req.deterministic;
  ro.progress = req.progress;
  ro.max_frames = req.max_frames;
  ro.save_map = req.save_map;
  ro.load_map = req.load_map;
  ro.stop = req.stop;
  ro.stream_trajectory = req.stream_trajectory;
  ro.realtime_rate = req.realtime_rate;
  const pipeline::RunResult r = pipeline::RunVio(*source, config, ro);
  const auto& s = r.stats;
  std::cout << fmt::format("dkvins run: {} frames ({} with estimate), {} keyframes, {} resets, mode {}\n",
                           s["frames"].get<int>(), s["frames_with_estimate"].get<int>(), s["keyframes"].get<int>(),
                           s["resets"].get<int>(), s["mode"].get<std::string>());
  std::cout << fmt::format("  init: {}\n", s["init_method"].get<std::string>());
  const auto& tot = s["timing"]["total_per_frame"];
  std::cout << fmt::format("  time per frame: median {:.2f} ms, p99 {:.2f} ms; real-time factor {:.2f}; peak memory {:.1f} MiB\n",
                           tot["median_ms"].get<double>(), tot["p99_ms"].get<double>(),
                           s["real_time_factor"].get<double>(), s["peak_memory_mib"].get<double>());
  if (s.contains("loop")) {
    const auto& l = s["loop"];
    std::cout << fmt::format("  loop closure: {} keyframes, {} candidates, {} verified, {} rejected, {} relocalizations\n",
                             l["keyframes"].get<int>(), l["candidates"].get<int>(), l["verified"].get<int>(),
                             l["rejected"].get<int>(), l["relocalizations"].get<int>());
    const int from_frontend = l.value("described_from_frontend", 0), keyframes = l["keyframes"].get<int>();
    if (from_frontend > 0)
      std::cout << (from_frontend == keyframes
                        ? fmt::format("  loop closure: all {} keyframes described with the front-end's features\n", keyframes)
                        : fmt::format("  loop closure: {} of {} keyframes described with the front-end's features\n",
                                      from_frontend, keyframes));
  }
  if (!req.out_dir.empty()) std::cout << "  wrote " << req.out_dir << "/{trajectory.tum,keyframes.tum,stats.json}\n";
  if (!req.gt_path.empty()) {
    const Trajectory gt = ReadTrajectoryAuto(req.gt_path);
    eval::EvalOptions eo;
    eo.alignment = eval::Alignment::kSE3;
    if (r.trajectory.size() < 3) {
      std::cout << "  ATE: not enough poses to evaluate\n";
      return 1;
    }
    const eval::AteResult ate = eval::ComputeAte(r.trajectory, gt, eo);
    std::cout << fmt::format("  ATE (SE3-aligned, {} poses): rmse {:.4f} m, mean {:.4f} m, max {:.4f} m\n",
                             ate.stats.count, ate.stats.rmse, ate.stats.mean, ate.stats.max);
    if (r.trajectory_loop.size() >= 3) {
      const eval::AteResult la = eval::ComputeAte(r.trajectory_loop, gt, eo);
      std::cout << fmt::format("  ATE loop-corrected ({} poses): rmse {:.4f} m, mean {:.4f} m, max {:.4f} m\n",
                               la.stats.count, la.stats.rmse, la.stats.mean, la.stats.max);
    }
  }
  return 0;
}

}  // namespace dkvins::app
