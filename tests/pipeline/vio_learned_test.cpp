// VIO end to end with the learned front-end (tracker: xfeat, MatchingTracker over the exported
// XFeat model): the real micro slice (MAV at rest) and a short rendered simulated sequence with
// ground truth. Skips when the `models` target has not exported xfeat.pt.
#include <filesystem>

#include <gtest/gtest.h>

#include "core/error.h"
#include "eval/metrics.h"
#include "io/trajectory_io.h"
#include "pipeline/vio_runner.h"
#include "sim/euroc_writer.h"
#include "rendered_run.h"
#include "support/test_paths.h"

namespace dkvins::pipeline {
namespace {

pipeline::SystemConfig Config(const std::string& name) {
  return pipeline::SystemConfig::LoadFile((test::SourceDir() / "configs/euroc" / (name + ".yaml")).string());
}

#define DKVINS_REQUIRE_XFEAT()                                                                          \
  if (!std::filesystem::exists(test::BinaryDir() / "models/xfeat.pt"))                                  \
  GTEST_SKIP() << "xfeat.pt not exported; run `cmake --build " << test::BinaryDir().string()            \
               << " --target models` (needs ../shared/models)"

TEST(VioLearned, XFeatOnRealSliceStaysAtRest) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro/mav0");
  DKVINS_REQUIRE_XFEAT();
  auto source = pipeline::OpenFrameSource((test::SharedDir() / "data/euroc_v101_micro").string());
  pipeline::RunOptions ro;
  ro.deterministic = true;
  ro.max_frames = 40;  // 2 s: keeps the test quick on a small CPU
  const pipeline::RunResult r = pipeline::RunVio(*source, Config("stereo_imu_xfeat"), ro);
  EXPECT_EQ(r.stats.counters.frames, 40);
  EXPECT_GE(r.trajectory.size(), 38u);
  EXPECT_EQ(r.stats.estimator.resets, 0);
  double moved = 0;
  for (const auto& p : r.trajectory) {
    ASSERT_TRUE(p.T_W_B.t().allFinite());
    moved = std::max(moved, (p.T_W_B.t() - r.trajectory.front().T_W_B.t()).norm());
  }
  std::cout << "xfeat real slice: max distance from start " << moved << " m\n";
  EXPECT_LT(moved, 0.02);  // ground truth: < 3 mm
}

TEST(VioLearned, XFeatOnSimulatedEasySequence) {
  DKVINS_REQUIRE_XFEAT();
  const auto dir = test::ScratchDir();
  const pipeline::RunResult r = test::RunOnRenderedEasy(dir, 3.0, Config("stereo_imu_xfeat"));
  EXPECT_EQ(r.stats.estimator.resets, 0);
  const Trajectory gt = test::RenderedGroundTruth(dir);
  const auto ate = eval::ComputeAte(io::ReadTumTrajectory((dir / "out/trajectory.tum").string()), gt, eval::EvalOptions{});
  std::cout << "xfeat image sim stereo_imu 3 s: ATE " << ate.stats.rmse << " m over " << ate.stats.count
            << " poses\n";
  EXPECT_GE(ate.stats.count, 55);
  EXPECT_LT(ate.stats.rmse, 0.05);
}

TEST(VioLearned, DiskLightGlueWithoutWeightsNamesFetchScript) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro/mav0");
  if (std::filesystem::exists(test::BinaryDir() / "models/disk.pt"))
    GTEST_SKIP() << "real DISK weights are present; the missing-weights message cannot be exercised";
  auto source = pipeline::OpenFrameSource((test::SharedDir() / "data/euroc_v101_micro").string());
  pipeline::RunOptions ro;
  ro.max_frames = 2;
  try {
    pipeline::RunVio(*source, Config("stereo_imu_disk_lightglue"), ro);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("scripts/fetch_models.sh"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace dkvins::pipeline
