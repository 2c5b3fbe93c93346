// Case 8 of issue 7: 2 s of frames without any feature (a textureless view) in a simulated
// sequence, through pipeline::RunVio (the frames exist but carry nothing; the feature csv cannot
// express an empty frame). Expected: a reset naming the cause, no NaN, re-initialization and
// accurate tracking again. (Relocalization needs loop closure, not in the pipeline yet.)
#include <gtest/gtest.h>

#include "eval/metrics.h"
#include "fault_injection.h"
#include "io/trajectory_io.h"
#include "pipeline/vio_runner.h"
#include "sim/feature_sim.h"

namespace dkvins::robustness {
namespace {

TEST(TexturelessSim, TwoSecondsWithoutFeaturesThenReinitializes) {
  sim::SimOptions o = DefaultSimOptions();
  o.duration_s = 12;
  sim::FeatureSequence seq = sim::SimulateFeatures(o);
  const Timestamp t0 = seq.frames.front().t, loss0 = t0 + 4'000'000'000, loss1 = t0 + 6'000'000'000;
  std::vector<long long> stamps;
  for (auto& f : seq.frames) {
    stamps.push_back(f.t);
    if (f.t >= loss0 && f.t < loss1) f.features.clear();
  }
  pipeline::FeatureFrameSource source(seq.frames, seq.imu, seq.cameras, seq.noise);
  pipeline::SystemConfig config;
  pipeline::RunOptions ro;
  ro.deterministic = true;
  const pipeline::RunResult r = pipeline::RunVio(source, config, ro);
  EXPECT_GE(r.stats.estimator.resets, 1) << pipeline::ToJson(r.stats).dump();
  for (const auto& p : r.trajectory) ASSERT_TRUE(p.T_W_B.t().allFinite() && p.T_W_B.so3().coeffs().allFinite());
  const Trajectory gt = io::ToTrajectory(seq.gt);
  const double before = AteRmse(r.trajectory, gt, t0, loss0), after = AteRmse(r.trajectory, gt, loss1 + 1'500'000'000, t0 + 12'000'000'000);
  const double cov_after = Coverage(r.trajectory, stamps, loss1 + 1'500'000'000, t0 + 12'000'000'000);
  std::cout << "  resets " << r.stats.estimator.resets << " " << pipeline::ToJson(r.stats)["reset_reasons"].dump() << ", ATE before " << before
            << " m, after " << after << " m, coverage after " << cov_after << "\n";
  EXPECT_LT(before, 0.03);
  EXPECT_GE(Coverage(r.trajectory, stamps, t0 + 100'000'000, loss0), 0.95);
  EXPECT_GE(cov_after, 0.95);
  EXPECT_LT(after, 0.05);
}

}  // namespace
}  // namespace dkvins::robustness
