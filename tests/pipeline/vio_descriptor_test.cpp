// The whole pipeline with the ORB descriptor front-end (configs/euroc/stereo_imu_orb.yaml): a
// short rendered simulated sequence with known ground truth, and the real EuRoC micro slice
// (MAV at rest: the ground truth moves < 3 mm).
#include <gtest/gtest.h>

#include "eval/metrics.h"
#include "io/trajectory_io.h"
#include "pipeline/vio_runner.h"
#include "sim/euroc_writer.h"
#include "rendered_run.h"
#include "support/test_paths.h"

namespace dkvins::pipeline {
namespace {

pipeline::SystemConfig OrbConfig() {
  return pipeline::SystemConfig::LoadFile((test::SourceDir() / "configs/euroc/stereo_imu_orb.yaml").string());
}

TEST(VioDescriptor, OrbStereoImuOnRenderedEasySequence) {
  const auto dir = test::ScratchDir();
  const pipeline::SystemConfig config = OrbConfig();
  ASSERT_EQ(config.frontend.tracker, "orb");
  const pipeline::RunResult r = test::RunOnRenderedEasy(dir, 4.0, config);
  EXPECT_EQ(r.stats.counters.frames, 81);
  EXPECT_EQ(r.stats.estimator.resets, 0);
  const Trajectory gt = test::RenderedGroundTruth(dir);
  const auto ate = eval::ComputeAte(io::ReadTumTrajectory((dir / "out/trajectory.tum").string()), gt, eval::EvalOptions{});
  std::cout << "image sim stereo_imu orb 4 s: ATE " << ate.stats.rmse << " m over " << ate.stats.count << " poses\n";
  EXPECT_GE(ate.stats.count, 78);
  EXPECT_LT(ate.stats.rmse, 0.01);  // measured 0.0023 m
}

TEST(VioDescriptor, OrbStereoImuOnRealSliceStaysAtRest) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro/mav0");
  auto source = pipeline::OpenFrameSource((test::SharedDir() / "data/euroc_v101_micro").string());
  pipeline::RunOptions ro;
  ro.deterministic = true;
  const pipeline::RunResult r = pipeline::RunVio(*source, OrbConfig(), ro);
  EXPECT_EQ(r.stats.counters.frames, 95);
  EXPECT_GE(r.trajectory.size(), 93u);
  EXPECT_EQ(r.stats.estimator.resets, 0);
  double moved = 0;
  for (const auto& p : r.trajectory) {
    ASSERT_TRUE(p.T_W_B.t().allFinite());
    moved = std::max(moved, (p.T_W_B.t() - r.trajectory.front().T_W_B.t()).norm());
  }
  std::cout << "real slice stereo_imu orb: max distance from start " << moved << " m\n";
  EXPECT_LT(moved, 0.02);  // measured 0.003 m (KLT bound: 0.02)
}

}  // namespace
}  // namespace dkvins::pipeline
