// The MSCKF's consistency (Monte Carlo, 20 runs of 6 s from the true state): the average pose
// NEES lies in the chi-square bounds, without and with SLAM features in the state; the gate's
// normalized innovations match their degrees of freedom. Release suite only (e2e label): whole runs.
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

// Starts the filter from the true state 1 s in (frame 20) and feeds it the rest of the sequence.
void RunFromTheTrueState(const sim::FeatureSequence& s, Msckf* f) {
  const int first = 20;
  const GroundTruthState* g = s.StateAt(s.frames[first].t);
  imu::NavState x;
  x.T_W_B = g->T_W_B;
  x.v_W = g->v_W;
  f->ProcessFrame(s.frames[first - 1], ImuBetween(s.imu, s.imu.front().t - 1, s.frames[first].t));
  f->StartFromState(x, s.frames[first].t);
  Feed(*f, s, first + 1, -1);
}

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
  RunFromTheTrueState(s, &f);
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

// One 6 s stereo run from the true state (the simulation's pixel noise 0.5 px, in the distorted
// image of EuRoC's radtan lens) with the filter assuming `pixel_sigma`: its gate statistics.
Msckf::GateStats GateStatsOfRun(double pixel_sigma, bool whiten_pinhole_by_lens) {
  const auto s = Simulate(sim::TrajectoryKind::kEasy, 6.0, 0.0, 7);
  MsckfOptions mo;
  mo.pixel_sigma = pixel_sigma;
  mo.whiten_pinhole_by_lens = whiten_pinhole_by_lens;
  Msckf f(MsckfType(backend::SensorMode::kStereoImu), mo, s.cameras, s.noise);
  RunFromTheTrueState(s, &f);
  EXPECT_TRUE(f.tracking());
  const Msckf::GateStats st = f.gate_stats();
  std::printf("pixel_sigma %.2f, pinhole whitened %d: %ld features gated, %ld rejected, mean d2/dof %.3f\n", pixel_sigma,
              whiten_pinhole_by_lens, st.tested, st.rejected, st.MeanD2PerDof());
  return st;
}

double RejectedFraction(const Msckf::GateStats& st) {
  return st.tested > 0 ? static_cast<double>(st.rejected) / static_cast<double>(st.tested) : 1.0;
}

// With the true noise whitened by the lens, d2 / dof of the null-space-projected features
// averages 1 (chi-square) and the 95 % gate rejects about 5 %. With one W for the whole radtan
// image the outer features' noise is underrated (d2 / dof 1.75, most features gated away); with
// 3x the true sigma the distances shrink ~9x and nothing is rejected, as on the rendered KLT runs
// at msckf.pixel_sigma 1.5 (docs/msckf.md).
TEST(Msckf, GateNormalizedInnovationsMatchTheirDegreesOfFreedomAtTheTrueNoiseWhitenedByTheLens) {
  const Msckf::GateStats st = GateStatsOfRun(0.5, true);
  ASSERT_GT(st.tested, 500);
  EXPECT_GT(st.MeanD2PerDof(), 0.8);
  EXPECT_LT(st.MeanD2PerDof(), 1.25);
  EXPECT_GT(RejectedFraction(st), 0.01);
  EXPECT_LT(RejectedFraction(st), 0.12);
  const Msckf::GateStats single = GateStatsOfRun(0.5, false);
  EXPECT_GT(single.MeanD2PerDof(), 1.4);
  const Msckf::GateStats wide = GateStatsOfRun(1.5, true);
  EXPECT_LT(wide.MeanD2PerDof(), 0.2);
  EXPECT_LT(RejectedFraction(wide), 0.01);
}

TEST(Msckf, MonteCarloPoseNeesIsWithinTheChiSquareBounds) { ExpectAveragePoseNeesWithinBounds(0); }

TEST(Msckf, MonteCarloPoseNeesWithSlamFeaturesIsWithinTheChiSquareBounds) { ExpectAveragePoseNeesWithinBounds(25); }

}  // namespace
}  // namespace dkvins::filter
