// The whole image pipeline (simulator renders, KLT tracks, estimator) on a short simulated
// stereo+IMU sequence with known ground truth, written to disk as an EuRoC folder.
#include <gtest/gtest.h>

#include "eval/metrics.h"
#include "io/trajectory_io.h"
#include "pipeline/vio_runner.h"
#include "sim/euroc_writer.h"
#include "rendered_run.h"
#include "support/test_paths.h"

namespace dkvins::pipeline {
namespace {

TEST(VioImageSim, StereoImuOnRenderedEasySequence) {
  const auto dir = test::ScratchDir();
  const auto config = pipeline::SystemConfig::LoadFile((test::SourceDir() / "configs/euroc/stereo_imu.yaml").string());
  const pipeline::RunResult r = test::RunOnRenderedEasy(dir, 6.0, config);
  EXPECT_EQ(r.stats.counters.frames, 121);
  EXPECT_EQ(r.stats.estimator.resets, 0);
  const Trajectory gt = test::RenderedGroundTruth(dir);
  const auto ate = eval::ComputeAte(io::ReadTumTrajectory((dir / "out/trajectory.tum").string()), gt, eval::EvalOptions{});
  std::cout << "image sim stereo_imu 6 s: ATE " << ate.stats.rmse << " m over " << ate.stats.count << " poses\n";
  EXPECT_GE(ate.stats.count, 118);
  EXPECT_LT(ate.stats.rmse, 0.01);
}

}  // namespace
}  // namespace dkvins::pipeline
