// End-to-end VIO on feature-level simulated sequences (no images): the estimator against
// known ground truth, in all three sensor modes.
#include <gtest/gtest.h>

#include "eval/metrics.h"
#include "io/trajectory_io.h"
#include "pipeline/vio_runner.h"
#include "sim/feature_sim.h"

namespace dkvins {
namespace {

struct SimCase {
  sim::TrajectoryKind kind;
  double duration;
  backend::SensorMode mode;
  double max_ate_m;
};

double RunCase(const SimCase& c, pipeline::RunResult* out = nullptr) {
  sim::SimOptions so;
  so.trajectory = c.kind;
  so.duration_s = c.duration;
  so.seed = 3;
  so.pixel_noise_sigma = 0.5;
  so.progress = false;
  const sim::FeatureSequence seq = sim::SimulateFeatures(so);
  pipeline::FeatureFrameSource source(seq.frames, seq.imu, seq.cameras, seq.noise);
  pipeline::SystemConfig config;
  config.estimator.mode = c.mode;
  pipeline::RunOptions ro;
  ro.deterministic = true;
  pipeline::RunResult r = pipeline::RunVio(source, config, ro);
  EXPECT_GT(r.trajectory.size(), seq.frames.size() * 9 / 10);
  eval::EvalOptions eo;
  const auto ate = eval::ComputeAte(r.trajectory, ToTrajectory(seq.gt), eo);
  if (out) *out = r;
  std::cout << "mode " << backend::ToString(c.mode) << " " << sim::ToString(c.kind) << " " << c.duration
            << " s: ATE rmse " << ate.stats.rmse << " m over " << ate.stats.count << " poses, resets "
            << r.stats["resets"] << "\n";
  return ate.stats.rmse;
}

TEST(VioFeatureSim, StereoImuEasy) {
  pipeline::RunResult r;
  EXPECT_LT(RunCase({sim::TrajectoryKind::kEasy, 15, backend::SensorMode::kStereoImu, 0}, &r), 0.03);
  EXPECT_EQ(r.stats["resets"].get<int>(), 0);
}

TEST(VioFeatureSim, StereoOnlyEasy) {
  EXPECT_LT(RunCase({sim::TrajectoryKind::kEasy, 15, backend::SensorMode::kStereo, 0}), 0.08);
}

TEST(VioFeatureSim, MonoImuEasy) {
  EXPECT_LT(RunCase({sim::TrajectoryKind::kEasy, 15, backend::SensorMode::kMonoImu, 0}), 0.10);
}

TEST(VioFeatureSim, DeterministicRunsAreIdentical) {
  pipeline::RunResult a, b;
  RunCase({sim::TrajectoryKind::kEasy, 6, backend::SensorMode::kStereoImu, 0}, &a);
  RunCase({sim::TrajectoryKind::kEasy, 6, backend::SensorMode::kStereoImu, 0}, &b);
  ASSERT_EQ(a.trajectory.size(), b.trajectory.size());
  for (size_t i = 0; i < a.trajectory.size(); ++i) {
    EXPECT_EQ(a.trajectory[i].t, b.trajectory[i].t);
    EXPECT_EQ(a.trajectory[i].T_W_B.t(), b.trajectory[i].T_W_B.t());
    EXPECT_EQ(a.trajectory[i].T_W_B.so3().coeffs(), b.trajectory[i].T_W_B.so3().coeffs());
  }
}

}  // namespace
}  // namespace dkvins
