// Failure detection and recovery: 1.5 s without any feature (a textureless view) in the
// middle of a simulated sequence must reset the estimator, never produce NaN, and track again.
#include <gtest/gtest.h>

#include "eval/metrics.h"
#include "io/trajectory_io.h"
#include "pipeline/vio_runner.h"
#include "sim/feature_sim.h"

namespace dkvins::pipeline {
namespace {

class TrackingLoss : public ::testing::TestWithParam<backend::SensorMode> {};

TEST_P(TrackingLoss, ResetsAndRecovers) {
  sim::SimOptions so;
  so.trajectory = sim::TrajectoryKind::kEasy;
  so.duration_s = 14;
  so.seed = 4;
  so.pixel_noise_sigma = 0.5;
  so.num_landmarks = 600;
  so.progress = false;
  sim::FeatureSequence seq = sim::SimulateFeatures(so);
  const Timestamp t0 = seq.frames.front().t;
  const Timestamp loss_begin = t0 + 6'000'000'000, loss_end = t0 + 7'500'000'000;
  for (auto& f : seq.frames)
    if (f.t >= loss_begin && f.t < loss_end) f.features.clear();
  pipeline::FeatureFrameSource source(seq.frames, seq.imu, seq.cameras, seq.noise);
  pipeline::SystemConfig config;
  config.estimator.mode = GetParam();
  pipeline::RunOptions ro;
  ro.deterministic = true;
  const pipeline::RunResult r = pipeline::RunVio(source, config, ro);

  EXPECT_GE(r.stats.estimator.resets, 1);
  bool reason_found = false;
  for (const std::string& why : r.stats.estimator.reset_reasons) reason_found |= why.find("too few") != std::string::npos;
  EXPECT_TRUE(reason_found) << pipeline::ToJson(r.stats)["reset_reasons"].dump();
  for (const auto& p : r.trajectory) ASSERT_TRUE(p.T_W_B.t().allFinite() && p.T_W_B.so3().coeffs().allFinite());
  // Tracking again after the loss: estimates for (almost) every frame of the last 5 s.
  int after = 0;
  for (const auto& p : r.trajectory) after += p.t >= loss_end + 1'500'000'000;
  EXPECT_GE(after, 95);
  // Accurate again after re-initialization (relative to the ground truth from there on).
  Trajectory tail;
  for (const auto& p : r.trajectory)
    if (p.t >= loss_end + 1'500'000'000) tail.push_back(p);
  const auto ate = eval::ComputeAte(tail, io::ToTrajectory(seq.gt), eval::EvalOptions{});
  std::cout << backend::ToString(GetParam()) << ": resets " << r.stats.estimator.resets << ", ATE after recovery "
            << ate.stats.rmse << " m\n";
  EXPECT_LT(ate.stats.rmse, 0.05);
}

INSTANTIATE_TEST_SUITE_P(Modes, TrackingLoss,
                         ::testing::Values(backend::SensorMode::kStereoImu, backend::SensorMode::kStereo,
                                           backend::SensorMode::kMonoImu),
                         [](const auto& info) { return backend::ToString(info.param); });

}  // namespace
}  // namespace dkvins::pipeline
