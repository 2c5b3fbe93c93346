// End-to-end VIO on feature-level simulated sequences (no images): the estimator against
// known ground truth, in all three sensor modes.
#include <gtest/gtest.h>

#include "eval/metrics.h"
#include "io/trajectory_io.h"
#include "pipeline/vio_runner.h"
#include "sim/feature_sim.h"

namespace dkvins::pipeline {
namespace {

struct SimCase {
  sim::TrajectoryKind kind;
  double duration;
  backend::SensorMode mode;
  double static_s = 1.0;  // motionless start
  bool deterministic = true;  // false: the threaded runner users get (two threads, solver time limits)
};

double RunCase(const SimCase& c, pipeline::RunResult* out = nullptr) {
  sim::SimOptions so;
  so.trajectory = c.kind;
  so.duration_s = c.duration;
  so.seed = 3;
  so.pixel_noise_sigma = 0.5;
  so.progress = false;
  so.num_landmarks = 600;
  so.static_s = c.static_s;
  if (c.static_s == 0.0) so.blend_s = 0.0;  // already at full speed at the first frame
  const sim::FeatureSequence seq = sim::SimulateFeatures(so);
  double nf = 0;
  for (const auto& f : seq.frames) nf += f.features.size();
  std::cout << "features per frame: " << nf / seq.frames.size() << "\n";
  pipeline::FeatureFrameSource source(seq.frames, seq.imu, seq.cameras, seq.noise);
  pipeline::SystemConfig config;
  config.estimator.mode = c.mode;
  pipeline::RunOptions ro;
  ro.deterministic = c.deterministic;
  pipeline::RunResult r = pipeline::RunVio(source, config, ro);
  EXPECT_GT(r.trajectory.size(), seq.frames.size() * 9 / 10);
  eval::EvalOptions eo;
  const auto ate = eval::ComputeAte(r.trajectory, io::ToTrajectory(seq.gt), eo);
  if (out) *out = r;
  std::cout << "mode " << backend::ToString(c.mode) << " " << sim::ToString(c.kind) << " " << c.duration
            << " s: ATE rmse " << ate.stats.rmse << " m over " << ate.stats.count << " poses, resets "
            << r.stats.estimator.resets << ", estimator median ms "
            << r.stats.timing.estimator_per_frame.median << " (opt "
            << r.stats.timing.optimization.median << ", marg "
            << r.stats.timing.marginalization.median << ")\n";
  return ate.stats.rmse;
}

TEST(VioFeatureSim, StereoImuEasy) {
  pipeline::RunResult r;
  EXPECT_LT(RunCase({sim::TrajectoryKind::kEasy, 15, backend::SensorMode::kStereoImu}, &r), 0.01);  // issue target (40 s images): 1 cm
  EXPECT_EQ(r.stats.estimator.resets, 0);
}

TEST(VioFeatureSim, StereoOnlyEasy) {
  EXPECT_LT(RunCase({sim::TrajectoryKind::kEasy, 15, backend::SensorMode::kStereo}), 0.02);
}

TEST(VioFeatureSim, MonoImuEasy) {
  EXPECT_LT(RunCase({sim::TrajectoryKind::kEasy, 15, backend::SensorMode::kMonoImu}), 0.03);  // issue target: 3 cm
}

// No static start: the mono initializer needs structure from motion + alignment.
TEST(VioFeatureSim, MonoImuMovingStartInitializesDynamically) {
  pipeline::RunResult r;
  const double ate = RunCase({sim::TrajectoryKind::kEasy, 15, backend::SensorMode::kMonoImu, 0.0}, &r);
  EXPECT_EQ(r.stats.estimator.init_method.rfind("dynamic", 0), 0u) << r.stats.estimator.init_method;
  EXPECT_LT(ate, 0.06);
}

// The threaded runner (the default: front-end and estimator threads, solver time limits) is as
// accurate as the deterministic run of the same sequence.
TEST(VioFeatureSim, ThreadedRunIsAsAccurateAsTheDeterministicOne) {
  const double deterministic = RunCase({sim::TrajectoryKind::kEasy, 15, backend::SensorMode::kStereoImu});
  pipeline::RunResult r;
  const double threaded = RunCase({sim::TrajectoryKind::kEasy, 15, backend::SensorMode::kStereoImu, 1.0, false}, &r);
  EXPECT_FALSE(r.stats.deterministic);
  EXPECT_EQ(r.stats.estimator.resets, 0);
  EXPECT_LT(threaded, 1.5 * deterministic + 0.001) << "deterministic " << deterministic << " m";
}

TEST(VioFeatureSim, DeterministicRunsAreIdentical) {
  pipeline::RunResult a, b;
  RunCase({sim::TrajectoryKind::kEasy, 6, backend::SensorMode::kStereoImu}, &a);
  RunCase({sim::TrajectoryKind::kEasy, 6, backend::SensorMode::kStereoImu}, &b);
  ASSERT_EQ(a.trajectory.size(), b.trajectory.size());
  for (size_t i = 0; i < a.trajectory.size(); ++i) {
    EXPECT_EQ(a.trajectory[i].t, b.trajectory[i].t);
    EXPECT_EQ(a.trajectory[i].T_W_B.t(), b.trajectory[i].T_W_B.t());
    EXPECT_EQ(a.trajectory[i].T_W_B.so3().coeffs(), b.trajectory[i].T_W_B.so3().coeffs());
  }
}

}  // namespace
}  // namespace dkvins::pipeline
