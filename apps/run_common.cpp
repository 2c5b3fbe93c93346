#include "run_common.h"

#include <fmt/format.h>

#include <chrono>
#include <filesystem>
#include <iostream>
#include <map>
#include <tuple>
#include <thread>

#include "command_registry.h"
#include "core/error.h"
#include "eval/metrics.h"
#include "eval/trajectory_input.h"
#include "io/trajectory_io.h"
#include "core/log.h"
#include "pipeline/calibration_scales.h"
#include "pipeline/live_map_observer.h"
#include "run_info.h"
#include "viewer/live_state.h"

namespace dkvins::app {
namespace fs = std::filesystem;

const std::vector<std::string>& RunOutputFiles() {
  static const std::vector<std::string> files = {"trajectory.tum", "keyframes.tum", "trajectory_loop.tum",
                                                 "stats.json"};
  return files;
}

void CheckOutputFolder(const std::string& out_dir, bool overwrite) {
  if (out_dir.empty() || overwrite) return;
  std::error_code ec;
  std::string found;
  for (const auto& f : RunOutputFiles())
    if (fs::exists(fs::path(out_dir) / f, ec)) found += (found.empty() ? "" : ", ") + f;
  if (!found.empty())
    throw ConfigError("--out " + out_dir + " holds an earlier run (" + found +
                      "): pass --overwrite to replace it, or choose another folder");
}

Trajectory ReadCheckedGroundTruth(const std::string& gt_path, const pipeline::FrameSource& source, int max_frames) {
  Trajectory gt = eval::ReadTrajectoryInput(gt_path, "--gt");
  Timestamp f0 = 0, f1 = 0;
  if (const auto* euroc = dynamic_cast<const pipeline::EurocFrameSource*>(&source)) {
    const auto& frames = euroc->dataset().frames();
    if (frames.empty()) return gt;
    const size_t n = max_frames > 0 ? std::min<size_t>(frames.size(), max_frames) : frames.size();
    f0 = frames.front().t;
    f1 = frames[n - 1].t;
  } else if (const auto* bag = dynamic_cast<const pipeline::BagFrameSource*>(&source)) {
    std::tie(f0, f1) = bag->FrameTimeSpan(max_frames);  // record times: within ms of the stamps
  } else {
    return gt;  // feature logs: checked when the ATE is computed
  }
  if (gt.back().t < f0 || gt.front().t > f1)
    throw ConfigError(fmt::format("--gt {}: its poses ({:.3f} .. {:.3f} s) do not overlap the dataset's frames "
                                  "({:.3f} .. {:.3f} s): ground truth of another sequence?",
                                  gt_path, ToSeconds(gt.front().t), ToSeconds(gt.back().t), ToSeconds(f0),
                                  ToSeconds(f1)));
  return gt;
}

namespace {
// --overwrite: the new run's files replace the old ones atomically (a failed write keeps the old
// complete file); files of the earlier run that this run did not rewrite are removed after it.
using FileTimes = std::map<std::string, fs::file_time_type>;

FileTimes EarlierOutputs(const std::string& out_dir) {
  FileTimes t;
  std::error_code ec;
  for (const auto& f : RunOutputFiles()) {
    const fs::path p = fs::path(out_dir) / f;
    if (fs::exists(p, ec)) t[p.string()] = fs::last_write_time(p, ec);
  }
  return t;
}

// The runner itself removes an earlier run's final files when it starts (pipeline/vio_runner.h),
// so a file of the earlier run that is gone now was removed, not rewritten: say so as well.
void RemoveStaleOutputs(const FileTimes& earlier) {
  std::error_code ec;
  for (const auto& [path, time] : earlier) {
    if (fs::exists(path, ec)) {
      if (fs::last_write_time(path, ec) != time) continue;  // rewritten by this run
      fs::remove(path, ec);
    }
    std::cout << "  removed " << path << " of the earlier run\n";
  }
}

// --viewer: serves `live`, prints the URL and, with --viewer-wait, waits for the first page.
std::unique_ptr<viewer::ViewerServer> StartViewer(const RunRequest& req, std::shared_ptr<viewer::LiveState> live) {
  auto server = std::make_unique<viewer::ViewerServer>(req.viewer_options, std::move(live));
  server->Start();
  std::cout << "viewer: " << server->url() << "\n" << std::flush;
  if (req.viewer_wait_s > 0) WaitForStopOr([&] { return server->clients() > 0; }, req.stop.token, req.viewer_wait_s);
  return server;
}
}  // namespace

void WaitForStopOr(const std::function<bool()>& done, const StopToken* token, double timeout_s) {
  const auto t0 = std::chrono::steady_clock::now();
  while (!done() && !(token && token->stop_requested()) &&
         !(timeout_s > 0 && std::chrono::steady_clock::now() - t0 > std::chrono::duration<double>(timeout_s)))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
}

int RunAndReport(const RunRequest& req, const pipeline::SystemConfig& config) {
  CheckOutputFolder(req.out_dir, req.overwrite);
  auto source = pipeline::OpenFrameSource(req.dataset, req.bag);
  // Ground truth before the first frame: a wrong file or another sequence's must not waste the run.
  Trajectory gt;
  if (!req.gt_path.empty()) gt = ReadCheckedGroundTruth(req.gt_path, *source, req.max_frames);
  pipeline::RunOptions ro;
  ro.out_dir = req.out_dir;
  ro.deterministic = req.deterministic;
  ro.progress = req.progress && !Globals().quiet;
  ro.run_info = MakeRunInfo(req.config_path, config, req.dataset);
  const FileTimes earlier = req.overwrite && !req.out_dir.empty() ? EarlierOutputs(req.out_dir) : FileTimes{};
  ro.max_frames = req.max_frames;
  ro.save_map = req.save_map;
  ro.load_map = req.load_map;
  ro.stop = req.stop;
  ro.stream_trajectory = req.stream_trajectory;
  ro.realtime_rate = req.realtime_rate;
  // --viewer: the server runs on its own threads; the runner only copies small values into `live`.
  auto live = req.viewer ? std::make_shared<viewer::LiveState>() : nullptr;
  std::unique_ptr<viewer::ViewerServer> server = live ? StartViewer(req, live) : nullptr;
  // map.enabled: the Gaussian-splat map trains on its own thread from the window's keyframes.
  auto mapper = config.map.enabled ? std::make_unique<pipeline::LiveMapObserver>(config.map, req.dataset) : nullptr;
  pipeline::FanoutObserver observers({live.get(), mapper.get()});
  if (!observers.empty()) ro.observer = &observers;
  const pipeline::RunResult r = pipeline::RunVio(*source, config, ro);
  if (mapper) mapper->Finish(req.out_dir);
  if (server && req.viewer_hold) {
    std::cout << "viewer: the run is done; still serving " << server->url() << " until Ctrl-C\n" << std::flush;
    WaitForStopOr([] { return false; }, req.stop.token, 0);
  }
  server.reset();
  RemoveStaleOutputs(earlier);
  const pipeline::RunStats& s = r.stats;
  std::cout << fmt::format("dkvins run: {} frames ({} with estimate), {} keyframes, {} resets, mode {}, front-end {}\n",
                           s.counters.frames, s.frames_with_estimate, s.keyframes, s.estimator.resets, s.mode,
                           FrontendName(config));
  std::cout << fmt::format("  init: {}\n", s.estimator.init_method);
  std::cout << fmt::format("  time per frame: median {:.2f} ms, p99 {:.2f} ms; real-time factor {:.2f}; peak memory {:.1f} MiB\n",
                           s.timing.total_per_frame.median, s.timing.total_per_frame.p99, s.real_time_factor,
                           s.peak_memory_mib);
  if (s.timing.frontend_extract)
    std::cout << fmt::format("  front-end per frame (mean): extract {:.2f} ms, match {:.2f} ms, geometry {:.2f} ms; estimator {:.2f} ms\n",
                             s.timing.frontend_extract->mean, s.timing.frontend_match->mean,
                             s.timing.frontend_geometry->mean, s.timing.estimator_per_frame.mean);
  if (s.loop) {
    const loop::LoopStats& l = *s.loop;
    const int described = l.keyframes - l.undescribed;
    std::cout << fmt::format(
        "  loop closure: {} keyframes, {} candidates, {} verified, {} rejected, {} relocalizations; {} keyframes "
        "described\n",
        l.keyframes, l.candidates, l.verified, l.rejected, l.relocalizations, described);
    if (l.described_from_frontend > 0)
      std::cout << (l.described_from_frontend == described
                        ? fmt::format("  loop closure: all {} described keyframes used the front-end's features\n", described)
                        : fmt::format("  loop closure: {} of {} described keyframes used the front-end's features\n",
                                      l.described_from_frontend, described));
  } else {
    std::cout << "  loop closure: off\n";
  }
  if (!req.out_dir.empty())
    std::cout << "  wrote " << req.out_dir << "/{trajectory.tum,keyframes.tum," << (s.loop ? "trajectory_loop.tum," : "")
              << (std::filesystem::exists(req.out_dir + "/calibration.yaml") ? "calibration.yaml," : "")
              << (config.output.state_csv ? "state.csv," : "")
              << (config.output.landmarks_ply ? fmt::format("landmarks.ply ({} points),", r.landmarks.size()) : "")
              << "stats.json}\n";
  if (!req.gt_path.empty()) {
    eval::EvalOptions eo;
    eo.alignment = eval::Alignment::kSE3;
    if (r.trajectory.size() < 3) {
      std::cout << "  ATE: not enough poses to evaluate\n";
      return kExitRunFailed;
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
  return kExitOk;
}

}  // namespace dkvins::app
