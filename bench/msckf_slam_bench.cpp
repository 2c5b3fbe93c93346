// dkvins_bench_msckf_slam: the MSCKF with and without SLAM features (msckf.max_slam_features)
// against the sliding window, with the shipped configs (configs/euroc/<mode>[_msckf].yaml):
//   the feature-level simulation of tests/pipeline/vio_msckf_test.cpp (easy, 15 s, 600
//   landmarks, 0.5 px), one sequence per seed, and the real EqVIO V1_01 tracks (mono_imu,
//   ../shared/data/euroc_v101_eqvio_30s, ASL ground truth) when present.
// Per run: ATE RMSE (SE3), the MSCKF / sliding-window ratio, estimator ms/frame (median),
// resets, deterministic mode. Timings are informative only.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "core/heap_tuning.h"
#include "eval/alignment.h"
#include "eval/metrics.h"
#include "filter/msckf.h"
#include "io/text_fields.h"
#include "io/trajectory_io.h"
#include "pipeline/calibration_scales.h"
#include "pipeline/frame_source.h"
#include "pipeline/system_config.h"
#include "pipeline/vio_runner.h"
#include "sim/feature_sim.h"

namespace dkvins::bench {
namespace {

int g_settle_frames = -1;  // --settle: msckf.init_settle_frames override

pipeline::SystemConfig Shipped(const std::string& name, int max_slam) {
  auto c = pipeline::SystemConfig::LoadFile(std::string(DKVINS_SOURCE_DIR) + "/configs/euroc/" + name + ".yaml");
  if (max_slam >= 0) c.msckf.max_slam_features = max_slam;
  if (g_settle_frames > 0) c.msckf.init_settle_frames = g_settle_frames;
  return c;
}

struct Run {
  double ate = 0, median_ms = 0;
  int resets = 0;
};

Run Evaluate(pipeline::FrameSource& source, const pipeline::SystemConfig& config, const Trajectory& gt) {
  pipeline::RunOptions ro;
  ro.deterministic = true;
  const pipeline::RunResult r = pipeline::RunVio(source, config, ro);
  Run out;
  out.ate = eval::ComputeAte(r.trajectory, gt, eval::EvalOptions{}).stats.rmse;
  out.median_ms = r.stats.timing.estimator_per_frame.median;
  out.resets = r.stats.estimator.resets;
  return out;
}

// Where a mono run loses accuracy: the filter fed directly (as the runner feeds it, the same
// config), its state against the truth at the hand-over from the initializer (velocity, roll /
// pitch, biases), its scale (Sim3 alignment), and the same filter started from the true state at
// the hand-over time (no initializer error).
void Diagnose(const std::string& mode, int seed, int max_slam, const sim::FeatureSequence& seq, const Trajectory& gt) {
  pipeline::SystemConfig cfg = Shipped(mode + "_msckf", max_slam);
  pipeline::ApplyCalibrationScales(&cfg, seq.cameras);
  auto run = [&](bool from_truth, Timestamp* handover, std::string* at_handover) {
    filter::Msckf f(cfg.estimator, cfg.msckf, seq.cameras, seq.noise);
    Trajectory est;
    pipeline::FeatureFrameSource source(seq.frames, seq.imu, seq.cameras, seq.noise);  // as the runner reads it
    pipeline::FrameInput in;
    while (source.Next(&in)) {
      const FeatureFrame& fr = in.features;
      if (from_truth && fr.t == *handover) {
        f.ProcessFrame(fr, in.imu);  // IMU up to the hand-over
        const GroundTruthState* g = seq.StateAt(fr.t);
        imu::NavState x;
        x.T_W_B = g->T_W_B;
        x.v_W = g->v_W;
        x.bg = g->gyro_bias;
        x.ba = g->accel_bias;
        f.StartFromState(x, fr.t);
      } else {
        const bool was = f.tracking();
        f.ProcessFrame(fr, in.imu);
        if (!from_truth && !was && f.tracking() && at_handover->empty()) {
          const filter::ImuState& x = f.state().imu;
          const GroundTruthState* g = seq.StateAt(x.t);
          *handover = fr.t;
          const Vec3 dth = so3::Log(Mat3(g->T_W_B.R().transpose() * x.R_W_B));
          const Vec3 dth_W = g->T_W_B.R() * dth;  // roll/pitch: about the world x, y axes
          *at_handover = fmt::format("v err {:.3f} m/s (|v| {:.2f}), roll/pitch err {:.3f} deg, bg err {:.4f}, ba err {:.3f}",
                                     (x.v_W - g->v_W).norm(), g->v_W.norm(), dth_W.head<2>().norm() * 180 / M_PI,
                                     (x.bg - g->gyro_bias).norm(), (x.ba - g->accel_bias).norm());
        }
      }
      // From the truth: only the filter's poses (the initializer's before it are in its own frame).
      if (from_truth && (fr.t < *handover || !f.tracking())) continue;
      if (auto p = f.LatestPose()) est.push_back(*p);
    }
    return est;
  };
  Timestamp handover = 0;
  std::string at;
  const Trajectory est = run(false, &handover, &at);
  eval::EvalOptions sim3;
  sim3.alignment = eval::Alignment::kSim3;
  const auto a_se3 = eval::ComputeAte(est, gt, eval::EvalOptions{});
  const auto a_sim3 = eval::ComputeAte(est, gt, sim3);
  const auto scale = eval::Align(a_se3.matched.est, a_se3.matched.gt, eval::Alignment::kSim3).scale;
  const Trajectory truth_start = run(true, &handover, &at);
  const double ate_truth = eval::ComputeAte(truth_start, gt, eval::EvalOptions{}).stats.rmse;
  fmt::print("diagnose {} seed {} slam {}: ATE se3 {:.4f} sim3 {:.4f} scale {:.4f}; at hand-over: {}; from the true state "
             "at the hand-over: ATE {:.4f}\n",
             mode, seed, max_slam, a_se3.stats.rmse, a_sim3.stats.rmse, scale, at, ate_truth);
}

std::vector<int> ParseInts(const std::string& s) {
  std::vector<int> out;
  for (const auto& p : io::text::SplitComma(s))
    if (!p.empty()) out.push_back(std::stoi(p));
  return out;
}

int Main(int argc, char** argv) {
  CLI::App app{"MSCKF SLAM features vs the sliding window"};
  std::string seeds = "1,2,3,4,5,6", slam = "0,25,50", modes = "stereo_imu,mono_imu";
  bool eqvio = true, diagnose = false;
  app.add_option("--seeds", seeds, "simulation seeds (comma separated)");
  app.add_option("--slam", slam, "msckf.max_slam_features values (comma separated)");
  app.add_option("--modes", modes, "stereo_imu,mono_imu");
  app.add_flag("--eqvio,!--no-eqvio", eqvio, "also the real EqVIO V1_01 tracks (mono_imu)");
  app.add_flag("--diagnose", diagnose, "per MSCKF run: hand-over errors, scale, a run from the true state");
  app.add_option("--settle", g_settle_frames, "msckf.init_settle_frames override (frames the initializer tracks first)");
  CLI11_PARSE(app, argc, argv);
  const std::vector<int> slams = ParseInts(slam);
  fmt::print("| case | max_slam | ATE msckf (m) | ATE sliding window (m) | ratio | msckf ms/frame | sw ms/frame | resets |\n");
  fmt::print("|---|---|---|---|---|---|---|---|\n");
  for (const auto& mode : io::text::SplitComma(modes))
    for (int seed : mode.empty() ? std::vector<int>{} : ParseInts(seeds)) {
      sim::SimOptions so;
      so.trajectory = sim::TrajectoryKind::kEasy;
      so.duration_s = 15;
      so.seed = static_cast<std::uint32_t>(seed);
      so.pixel_noise_sigma = 0.5;
      so.num_landmarks = 600;
      so.progress = false;
      const sim::FeatureSequence seq = sim::SimulateFeatures(so);
      const Trajectory gt = io::ToTrajectory(seq.gt);
      pipeline::FeatureFrameSource sw_source(seq.frames, seq.imu, seq.cameras, seq.noise);
      const Run w = Evaluate(sw_source, Shipped(mode, -1), gt);
      for (int m : slams) {
        pipeline::FeatureFrameSource source(seq.frames, seq.imu, seq.cameras, seq.noise);
        const Run f = Evaluate(source, Shipped(mode + "_msckf", m), gt);
        fmt::print("| sim easy 15 s {} seed {} | {} | {:.4f} | {:.4f} | {:.2f} | {:.2f} | {:.2f} | {} |\n", mode, seed, m,
                   f.ate, w.ate, f.ate / w.ate, f.median_ms, w.median_ms, f.resets);
        if (diagnose) Diagnose(mode, seed, m, seq, gt);
        std::fflush(stdout);
      }
    }
  const char* env = std::getenv("DKVINS_SHARED_DIR");
  const std::string shared = env && *env ? env : std::string(DKVINS_SOURCE_DIR) + "/../shared";
  const std::string csv = shared + "/data/euroc_v101_eqvio_30s/eqvio_processed_30s.csv";
  const std::string gt_path = shared + "/data/euroc_groundtruth/V1_01_easy_original.txt";
  if (eqvio && std::filesystem::exists(csv) && std::filesystem::exists(gt_path)) {
    const Trajectory gt = io::ReadTumTrajectory(gt_path);
    for (int m : slams) {
      auto source = pipeline::OpenFrameSource(csv);
      const Run f = Evaluate(*source, Shipped("mono_imu_msckf", m), gt);
      fmt::print("| eqvio V1_01 30 s mono_imu | {} | {:.4f} | - | - | {:.2f} | - | {} |\n", m, f.ate, f.median_ms, f.resets);
      std::fflush(stdout);
    }
  } else if (eqvio) {
    fmt::print("(EqVIO tracks or ground truth not found under {}: skipped)\n", shared);
  }
  return 0;
}

}  // namespace
}  // namespace dkvins::bench

int main(int argc, char** argv) {
  dkvins::KeepFreedMemoryInHeap();  // as the dkvins CLI: the same allocator behaviour as a real run
  return dkvins::bench::Main(argc, argv);
}
