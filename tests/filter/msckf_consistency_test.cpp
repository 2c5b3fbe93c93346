// The MSCKF's consistency (Monte Carlo, 20 runs of 6 s from the true state): the average pose
// NEES lies in the chi-square bounds, without and with SLAM features in the state. Release suite only (e2e label): 20 whole runs.
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "filter/ekf_update.h"
#include "filter/msckf.h"
#include "msckf_sim_feed.h"

namespace dkvins::filter {
namespace {

using test::Feed;
using test::ImuBetween;
using test::MsckfType;
using test::Simulate;

// Pose NEES of the IMU at the end of a short run started from the true state.
double FinalPoseNees(std::uint32_t seed, bool fej, int max_slam_features) {
  const auto s = Simulate(sim::TrajectoryKind::kEasy, 6.0, 0.0, seed);
  MsckfOptions mo;
  mo.first_estimate_jacobians = fej;
  mo.max_slam_features = max_slam_features;
  mo.pixel_sigma = 0.5;  // the simulation's
  mo.init_velocity_sigma = 1e-3;
  mo.init_gyro_bias_sigma = 0.003;  // the simulation draws the biases with these
  mo.init_accel_bias_sigma = 0.03;
  mo.init_roll_pitch_sigma_rad = 1e-3;
  Msckf f(MsckfType(backend::SensorMode::kStereoImu), mo, s.cameras, s.noise);
  const int first = 20;  // 1 s in
  const GroundTruthState* g = s.StateAt(s.frames[first].t);
  imu::NavState x;
  x.T_W_B = g->T_W_B;
  x.v_W = g->v_W;
  f.ProcessFrame(s.frames[first - 1], ImuBetween(s.imu, s.imu.front().t - 1, s.frames[first].t));
  f.StartFromState(x, s.frames[first].t);
  Feed(f, s, first + 1, -1);
  if (!f.tracking()) return 1e9;
  const ImuState& est = f.state().imu;
  const GroundTruthState* gt = s.StateAt(est.t);
  Eigen::Matrix<double, 6, 1> err;
  err << so3::Log(Mat3(est.R_W_B.transpose() * gt->T_W_B.R())), gt->T_W_B.t() - est.p_W;
  const Mat6 P = f.state().P.topLeftCorner<6, 6>();
  return err.dot(P.ldlt().solve(err));
}

// The average over `runs` seeds, checked against the 95 % two-sided bounds of the mean of `runs`
// chi-square(6) variables.
void ExpectAveragePoseNeesWithinBounds(int max_slam_features) {
  const int runs = 20;
  double sum = 0;
  for (int k = 0; k < runs; ++k) sum += FinalPoseNees(100 + k, true, max_slam_features);
  const double nees = sum / runs;
  const double lo = ChiSquareQuantile(6 * runs, 0.025) / runs;
  const double hi = ChiSquareQuantile(6 * runs, 0.975) / runs;
  EXPECT_GT(nees, lo);
  EXPECT_LT(nees, hi);
  std::printf("max_slam_features %d: average pose NEES over %d runs: %.2f (bounds %.2f .. %.2f)\n", max_slam_features,
              runs, nees, lo, hi);
  ::testing::Test::RecordProperty("average_pose_nees", std::to_string(nees));
}

TEST(Msckf, MonteCarloPoseNeesIsWithinTheChiSquareBounds) { ExpectAveragePoseNeesWithinBounds(0); }

TEST(Msckf, MonteCarloPoseNeesWithSlamFeaturesIsWithinTheChiSquareBounds) { ExpectAveragePoseNeesWithinBounds(25); }

}  // namespace
}  // namespace dkvins::filter
