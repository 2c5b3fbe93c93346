// The standard deviations of OUT/state.csv against ground truth, for both back-ends, on a 10 s
// feature-level simulation (easy, 0.5 px noise, the estimators told 0.5 px): per axis, the
// fraction of frames whose error lies within 3 sigma, and the mean NEES of each 3-vector (its
// 3x3 block of the covariance). The gauge (position, yaw) is the first estimated frame's: the
// ground truth is moved onto it (position and yaw) before the errors are taken, since both
// back-ends fix the gauge by a prior on that state.
// Release suite only (e2e label): two whole runs.
#include <cmath>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "backend/estimator.h"
#include "filter/make_estimator.h"
#include "sim/feature_sim.h"
#include "support/feature_sequence_run.h"

namespace dkvins::filter {
namespace {

using backend::Mat15;

struct BlockScore {
  Eigen::Vector3d within_3_sigma = Eigen::Vector3d::Zero();  // fraction of frames, per axis
  double mean_nees = 0;                                      // of the 3-vector, chi-square(3) if consistent
};
struct Consistency {
  BlockScore block[5];  // p, theta, v, bg, ba (state_covariance.h order)
  int frames = 0, without_covariance = 0;
};

const char* kBlockName[5] = {"position", "orientation", "velocity", "gyro bias", "accel bias"};

// Errors (estimate minus truth, orientation as Log(R_true^T R_est)) of one frame, in the
// covariance's order, with the truth moved into the estimate's gauge.
Eigen::Matrix<double, 15, 1> ErrorOf(const imu::NavState& x, const GroundTruthState& g, const SE3& gauge) {
  const SE3 T_true = gauge * g.T_W_B;
  Eigen::Matrix<double, 15, 1> e;
  e << x.T_W_B.t() - T_true.t(), so3::Log(Mat3(T_true.R().transpose() * x.T_W_B.R())),
      x.v_W - gauge.R() * g.v_W, x.bg - g.gyro_bias, x.ba - g.accel_bias;
  return e;
}

Consistency RunWithCovariance(const std::string& type) {
  sim::SimOptions so;
  so.trajectory = sim::TrajectoryKind::kEasy;
  so.duration_s = 10.0;
  so.num_landmarks = 600;
  so.pixel_noise_sigma = 0.5;
  so.seed = 7;
  so.progress = false;
  const sim::FeatureSequence s = sim::SimulateFeatures(so);
  backend::EstimatorOptions eo;
  eo.type = type;
  eo.mode = backend::SensorMode::kStereoImu;
  eo.pixel_sigma = 0.5;
  eo.max_solver_time_s = 1e6;
  eo.num_threads = 1;
  MsckfOptions mo;
  mo.pixel_sigma = 0.5;
  auto e = MakeVioEstimator(eo, mo, s.cameras, s.noise);
  e->EnableStateCovariance(true);
  frontend::FeatureVelocity velocity;
  Consistency c;
  std::optional<SE3> gauge;
  size_t next_imu = 0;
  for (FeatureFrame f : s.frames) {
    ImuSamples imu;
    while (next_imu < s.imu.size() && s.imu[next_imu].t <= f.t) imu.push_back(s.imu[next_imu++]);
    velocity.Fill(&f);
    e->ProcessFrame(f, imu);
    const auto x = e->LatestState();
    const auto pose = e->LatestPose();
    const GroundTruthState* g = pose ? s.StateAt(pose->t) : nullptr;
    if (!x || !g) continue;
    if (!gauge) {  // the truth's first pose moved onto the estimate's in position and yaw
      const Mat3 R = x->T_W_B.R() * g->T_W_B.R().transpose();
      const double yaw = std::atan2(R(1, 0), R(0, 0));
      const Mat3 Rz = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
      gauge = SE3(Quat(Rz), x->T_W_B.t() - Rz * g->T_W_B.t());
    }
    const auto P = e->LatestStateCovariance();
    ++c.frames;
    if (!P) {
      ++c.without_covariance;
      continue;
    }
    const auto err = ErrorOf(*x, *g, *gauge);
    for (int b = 0; b < 5; ++b) {
      const Mat3 Pb = P->block<3, 3>(3 * b, 3 * b);
      const Vec3 eb = err.segment<3>(3 * b);
      for (int k = 0; k < 3; ++k) c.block[b].within_3_sigma(k) += std::abs(eb(k)) < 3 * std::sqrt(Pb(k, k));
      c.block[b].mean_nees += eb.dot(Pb.ldlt().solve(eb));
    }
  }
  const int n = c.frames - c.without_covariance;
  for (auto& b : c.block) {
    b.within_3_sigma /= std::max(1, n);
    b.mean_nees /= std::max(1, n);
  }
  std::printf("%s: %d frames, %d without covariance\n", type.c_str(), c.frames, c.without_covariance);
  for (int b = 0; b < 5; ++b)
    std::printf("  %-12s within 3 sigma %.3f %.3f %.3f   mean NEES %.2f (3 if consistent)\n", kBlockName[b],
                c.block[b].within_3_sigma(0), c.block[b].within_3_sigma(1), c.block[b].within_3_sigma(2),
                c.block[b].mean_nees);
  return c;
}

void ExpectConsistent(const Consistency& c, double min_within, double max_nees) {
  EXPECT_GT(c.frames, 150);
  EXPECT_LE(c.without_covariance, c.frames / 50);
  for (int b = 0; b < 5; ++b) {
    for (int k = 0; k < 3; ++k) EXPECT_GE(c.block[b].within_3_sigma(k), min_within) << kBlockName[b] << " axis " << k;
    EXPECT_LT(c.block[b].mean_nees, max_nees) << kBlockName[b];
    EXPECT_GT(c.block[b].mean_nees, 0.05) << kBlockName[b] << ": standard deviations far too large";
  }
}

// The sliding window is overconfident, most in tilt and the accelerometer bias while it stands
// still at the start (frames 20-60: errors of 5-6 sigma about body x and z and in ba_y, 1-3 sigma
// later): measured on seed 7, position 1.00/0.92/0.96 within 3 sigma, orientation 0.84/1.00/0.65,
// velocity 0.86/0.97/0.95, gyro bias 0.87/1.00/1.00, accel bias 1.00/0.63/1.00; mean NEES 5.3,
// 13.5, 9.4, 8.7, 17.8. The covariance itself is that of the solved problem (checked against
// ceres::Covariance in tests/backend/state_covariance_test.cpp): the estimator (no first-estimate
// Jacobians, zero-motion factors on repeated images at rest) claims more than it knows. Bounds:
// standard deviations at most ~2.5x too small on average.
TEST(StateCovariance, SlidingWindowStandardDeviationsFollowTheErrorsWithinItsKnownOverconfidence) {
  ExpectConsistent(RunWithCovariance("sliding_window"), 0.6, 25.0);
}

// Measured on seed 7: every axis within 3 sigma in >= 0.93 of the frames, mean NEES 2.0-5.3.
TEST(StateCovariance, MsckfStandardDeviationsMatchTheErrors) {
  ExpectConsistent(RunWithCovariance("msckf"), 0.9, 9.0);
}

}  // namespace
}  // namespace dkvins::filter
