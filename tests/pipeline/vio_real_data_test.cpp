// VIO on the real EuRoC data in ../shared/data: the 95-frame stereo slice (MAV at rest) in all
// three modes, and 30 s of real V1_01 feature tracks + IMU in mono+IMU.
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "eval/metrics.h"
#include "io/trajectory_io.h"
#include "pipeline/vio_runner.h"
#include "support/test_paths.h"

namespace dkvins {
namespace {

pipeline::SystemConfig ConfigFor(const std::string& mode) {
  return pipeline::SystemConfig::LoadFile((test::SourceDir() / "configs/euroc" / (mode + ".yaml")).string());
}

double MaxDistanceFromStart(const Trajectory& t) {
  double d = 0;
  for (const auto& p : t) d = std::max(d, (p.T_W_B.t() - t.front().T_W_B.t()).norm());
  return d;
}

class MicroSlice : public ::testing::TestWithParam<std::string> {};

// The MAV moves < 3 mm in these 4.75 s (ground truth), so the estimate must stay put.
TEST_P(MicroSlice, RunsInitializesAndStaysAtRest) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro/mav0");
  const std::string mode = GetParam();
  auto source = pipeline::OpenFrameSource((test::SharedDir() / "data/euroc_v101_micro").string());
  pipeline::RunOptions ro;
  ro.deterministic = true;
  const pipeline::RunResult r = pipeline::RunVio(*source, ConfigFor(mode), ro);
  EXPECT_EQ(r.stats["frames"].get<int>(), 95);
  EXPECT_GE(r.trajectory.size(), 93u);
  EXPECT_EQ(r.stats["resets"].get<int>(), 0);
  for (const auto& p : r.trajectory) ASSERT_TRUE(p.T_W_B.t().allFinite() && p.T_W_B.so3().coeffs().allFinite());
  const double moved = MaxDistanceFromStart(r.trajectory);
  std::cout << mode << ": init '" << r.stats["init_method"].get<std::string>() << "', max distance from start "
            << moved << " m\n";
  if (mode != "stereo") {
    EXPECT_EQ(r.stats["init_method"].get<std::string>().rfind("static", 0), 0u) << "expected a static initialization";
  }
  EXPECT_LT(moved, 0.02);
}

INSTANTIATE_TEST_SUITE_P(AllModes, MicroSlice, ::testing::Values("stereo_imu", "mono_imu", "stereo"));

// 30 s of real motion: target ATE <= 5 cm (SE3-aligned) against the original ASL ground truth.
TEST(EqvioTracks, MonoImuAgainstOriginalGroundTruth) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_eqvio_30s/eqvio_processed_30s.csv");
  DKVINS_REQUIRE_SHARED("data/euroc_groundtruth/V1_01_easy_original.txt");
  auto source = pipeline::OpenFrameSource((test::SharedDir() / "data/euroc_v101_eqvio_30s/eqvio_processed_30s.csv").string());
  pipeline::RunOptions ro;
  ro.deterministic = true;
  const pipeline::RunResult r = pipeline::RunVio(*source, ConfigFor("mono_imu"), ro);
  EXPECT_EQ(r.stats["frames"].get<int>(), 601);
  EXPECT_GE(r.trajectory.size(), 590u);
  const Trajectory gt = ReadTumTrajectory((test::SharedDir() / "data/euroc_groundtruth/V1_01_easy_original.txt").string());
  const auto ate = eval::ComputeAte(r.trajectory, gt, eval::EvalOptions{});
  std::cout << "eqvio mono_imu: ATE " << ate.stats.rmse << " m over " << ate.stats.count << " poses, resets "
            << r.stats["resets"] << "\n";
  EXPECT_GE(ate.stats.count, 570);
  EXPECT_LT(ate.stats.rmse, 0.05);
}

TEST(Deterministic, TwoRunsWriteIdenticalTrajectoryFiles) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_eqvio_30s/eqvio_processed_30s.csv");
  const std::string csv = (test::SharedDir() / "data/euroc_v101_eqvio_30s/eqvio_processed_30s.csv").string();
  const auto dir = test::ScratchDir();
  auto read = [](const std::filesystem::path& p) {
    std::ifstream f(p);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
  };
  for (const char* run : {"a", "b"}) {
    auto source = pipeline::OpenFrameSource(csv);
    pipeline::RunOptions ro;
    ro.deterministic = true;
    ro.max_frames = 200;
    ro.out_dir = (dir / run).string();
    pipeline::RunVio(*source, ConfigFor("mono_imu"), ro);
  }
  const std::string a = read(dir / "a/trajectory.tum"), b = read(dir / "b/trajectory.tum");
  EXPECT_GT(a.size(), 1000u);
  EXPECT_EQ(a, b);
  EXPECT_EQ(read(dir / "a/keyframes.tum"), read(dir / "b/keyframes.tum"));
}

}  // namespace
}  // namespace dkvins
