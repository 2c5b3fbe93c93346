// VIO on the real EuRoC data in ../shared/data: the 95-frame stereo slice (MAV at rest) in all
// three modes, and 30 s of real V1_01 feature tracks + IMU in mono+IMU.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include <gtest/gtest.h>

#include "eval/metrics.h"
#include "io/trajectory_io.h"
#include "pipeline/vio_runner.h"
#include "support/test_paths.h"

namespace dkvins::pipeline {
namespace {

pipeline::SystemConfig ConfigFor(const std::string& mode) {
  return pipeline::SystemConfig::LoadFile((test::SourceDir() / "configs/euroc" / (mode + ".yaml")).string());
}

class MicroSlice : public ::testing::TestWithParam<std::string> {};

// Angle between the gravity directions in the body frame (roll and pitch; both worlds are
// gravity-aligned, so yaw does not enter), degrees.
double TiltErrorDeg(const StampedPose& est, const StampedPose& gt) {
  const Vec3 up_est = est.T_W_B.R().transpose() * Vec3::UnitZ(), up_gt = gt.T_W_B.R().transpose() * Vec3::UnitZ();
  return std::acos(std::clamp(up_est.dot(up_gt), -1.0, 1.0)) * 180.0 / M_PI;
}

// The MAV rests in these 4.75 s (ground-truth positions spread 0.8 mm rms), so "the estimate
// stays put" is what a frozen estimator would do too. Checked instead: the estimator ran
// (keyframes, solver iterations), the position error against the slice's ground truth is near
// its measured value, and with the IMU the tilt (gravity in the body frame, which only the
// accelerometer gives: the body is 70 deg from level) matches the ground truth at every frame.
TEST_P(MicroSlice, RunsInitializesAndMatchesTheGroundTruthAtRest) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro/mav0");
  const std::string mode = GetParam();
  auto source = pipeline::OpenFrameSource((test::SharedDir() / "data/euroc_v101_micro").string());
  pipeline::RunOptions ro;
  ro.deterministic = true;
  const pipeline::RunResult r = pipeline::RunVio(*source, ConfigFor(mode), ro);
  EXPECT_EQ(r.stats.counters.frames, 95);
  EXPECT_GE(r.trajectory.size(), 93u);
  EXPECT_EQ(r.stats.estimator.resets, 0);
  EXPECT_GE(r.stats.keyframes, 5);
  EXPECT_GT(r.stats.estimator.ceres_iterations, 50);
  for (const auto& p : r.trajectory) ASSERT_TRUE(p.T_W_B.t().allFinite() && p.T_W_B.so3().coeffs().allFinite());

  const Trajectory gt = io::ReadEurocTrajectory(
      (test::SharedDir() / "data/euroc_v101_micro/mav0/state_groundtruth_estimate0/groundtruth_openvins.csv").string());
  const auto ate = eval::ComputeAte(r.trajectory, gt, eval::EvalOptions{});
  std::map<Timestamp, StampedPose> gt_at;
  for (const StampedPose& p : gt) gt_at[p.t] = p;
  double max_tilt_deg = 0;
  for (const StampedPose& p : r.trajectory)
    if (gt_at.count(p.t)) max_tilt_deg = std::max(max_tilt_deg, TiltErrorDeg(p, gt_at[p.t]));
  std::cout << mode << ": init '" << r.stats.estimator.init_method << "', ATE " << ate.stats.rmse
            << " m over " << ate.stats.count << " poses, max tilt error " << max_tilt_deg << " deg\n";
  EXPECT_GE(ate.stats.count, 90);
  // Twice the measured value (stereo_imu, mono_imu, stereo) plus 1 mm.
  const double measured_ate = mode == "stereo_imu" ? 1.02e-3 : mode == "mono_imu" ? 2.93e-3 : 1.04e-3;
  EXPECT_LT(ate.stats.rmse, 2 * measured_ate + 0.001);
  if (mode != "stereo") {
    EXPECT_EQ(r.stats.estimator.init_method.rfind("static", 0), 0u) << "expected a static initialization";
    EXPECT_LT(max_tilt_deg, 2.0);  // measured 0.83 (stereo_imu), 0.94 (mono_imu); identity would be 113
  }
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
  EXPECT_EQ(r.stats.counters.frames, 601);
  EXPECT_GE(r.trajectory.size(), 590u);
  const Trajectory gt = io::ReadTumTrajectory((test::SharedDir() / "data/euroc_groundtruth/V1_01_easy_original.txt").string());
  const auto ate = eval::ComputeAte(r.trajectory, gt, eval::EvalOptions{});
  std::cout << "eqvio mono_imu: ATE " << ate.stats.rmse << " m over " << ate.stats.count << " poses, resets "
            << r.stats.estimator.resets << "\n";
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

// The estimator's results may not depend on where the heap put its blocks: with the time offset
// free, Ceres' address order of the window's blocks against the calibration blocks once changed
// the summation order, and a run after another run in the same process differed at frame 104
// (by 4e-13 m, growing from there). A run of another config first, then two identical runs, on
// either back-end (the MSCKF starts through the sliding window's initializers).
class DeterministicBackends : public ::testing::TestWithParam<std::string> {};

TEST_P(DeterministicBackends, RunsWithTheTimeOffsetFreeAreIdenticalWhateverRanBeforeInTheProcess) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro/mav0");
  DKVINS_REQUIRE_SHARED("data/euroc_v101_eqvio_30s/eqvio_processed_30s.csv");
  pipeline::RunOptions ro;
  ro.deterministic = true;
  {
    auto source = pipeline::OpenFrameSource((test::SharedDir() / "data/euroc_v101_micro").string());
    pipeline::RunVio(*source, ConfigFor("stereo_imu"), ro);
  }
  pipeline::SystemConfig config = ConfigFor("mono_imu");
  config.estimator.type = GetParam();
  config.estimator.estimate_td = true;
  ro.max_frames = 300;
  std::vector<Trajectory> runs;
  for (int k = 0; k < 2; ++k) {
    auto source = pipeline::OpenFrameSource((test::SharedDir() / "data/euroc_v101_eqvio_30s/eqvio_processed_30s.csv").string());
    runs.push_back(pipeline::RunVio(*source, config, ro).trajectory);
  }
  ASSERT_GT(runs[0].size(), 250u);
  ASSERT_EQ(runs[0].size(), runs[1].size());
  for (size_t i = 0; i < runs[0].size(); ++i) {
    ASSERT_EQ(runs[0][i].T_W_B.t(), runs[1][i].T_W_B.t()) << "pose " << i;
    ASSERT_EQ(runs[0][i].T_W_B.so3().coeffs(), runs[1][i].T_W_B.so3().coeffs()) << "pose " << i;
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, DeterministicBackends, ::testing::Values("sliding_window", "msckf"));

}  // namespace
}  // namespace dkvins::pipeline
