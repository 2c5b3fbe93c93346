// The propagated 15x15 covariance against the empirical covariance of many noisy integrations.
// Simulated noise is discrete, per sample: white noise with std density * sqrt(rate) and a bias
// random walk with std random_walk * sqrt(dt) per step (the usual discretization of the
// continuous Kalibr/EuRoC densities).
#include <random>

#include <gtest/gtest.h>

#include "imu/analytic_imu_trajectory.h"
#include "imu/preintegration.h"

namespace dkvins::imu {
namespace {

TEST(PreintegrationCovariance, MatchesMonteCarlo) {
  const test::AnalyticImuTrajectory traj;
  const Timestamp t0 = 2'000'000'000, step = 5'000'000;  // 200 Hz
  const Timestamp t1 = t0 + 1'000'000'000;
  const ImuSamples clean = traj.Samples(t0, t1, step);
  ImuNoise noise;  // EuRoC ADIS16448 densities, scaled up to make the test less trivial
  noise.gyro_noise_density *= 5;
  noise.accel_noise_density *= 5;
  noise.gyro_random_walk *= 5;
  noise.accel_random_walk *= 5;
  const double h = ToSeconds(step);
  const double sd_g = noise.gyro_noise_density / std::sqrt(h), sd_a = noise.accel_noise_density / std::sqrt(h);
  const double sd_bg = noise.gyro_random_walk * std::sqrt(h), sd_ba = noise.accel_random_walk * std::sqrt(h);

  Preintegration nominal(traj.bg, traj.ba, noise);
  nominal.Add(clean);
  const Mat15 P = nominal.covariance();

  std::mt19937 rng(12345);
  std::normal_distribution<double> n01(0.0, 1.0);
  auto randn = [&] { return Vec3(n01(rng), n01(rng), n01(rng)); };
  const int kRuns = 1000;
  std::vector<Vec15> errors;
  errors.reserve(kRuns);
  for (int run = 0; run < kRuns; ++run) {
    Vec3 dbg = Vec3::Zero(), dba = Vec3::Zero();  // true bias drift from the start value
    Preintegration p(traj.bg, traj.ba, noise);
    for (size_t k = 0; k < clean.size(); ++k) {
      ImuSample s = clean[k];
      s.gyro += dbg + sd_g * randn();
      s.accel += dba + sd_a * randn();
      p.Add(s);
      if (k + 1 < clean.size()) {
        dbg += sd_bg * randn();
        dba += sd_ba * randn();
      }
    }
    Vec15 e;
    e.segment<3>(kIdxP) = p.delta_p() - nominal.delta_p();
    e.segment<3>(kIdxR) = so3::Log(Quat(nominal.delta_q().conjugate() * p.delta_q()));
    e.segment<3>(kIdxV) = p.delta_v() - nominal.delta_v();
    // Every component is "estimate minus truth": the bias estimate stays at its start value
    // while the true bias drifts, so its error is -drift. This is also the sign structure of
    // the IMU factor residual (r_b = b_j - b_i against dp(b_i)).
    e.segment<3>(kIdxBg) = -dbg;
    e.segment<3>(kIdxBa) = -dba;
    errors.push_back(e);
  }
  Vec15 mean = Vec15::Zero();
  for (const Vec15& e : errors) mean += e;
  mean /= kRuns;
  Mat15 C = Mat15::Zero();
  for (const Vec15& e : errors) C += (e - mean) * (e - mean).transpose();
  C /= (kRuns - 1);

  for (int i = 0; i < 15; ++i) {
    const double ratio = C(i, i) / P(i, i);
    EXPECT_GT(ratio, 0.85) << "diag " << i << " empirical " << C(i, i) << " propagated " << P(i, i);
    EXPECT_LT(ratio, 1.15) << "diag " << i << " empirical " << C(i, i) << " propagated " << P(i, i);
  }
  // Correlations (off-diagonal structure) agree too.
  double worst = 0;
  for (int i = 0; i < 15; ++i)
    for (int j = 0; j < i; ++j) {
      const double rho_p = P(i, j) / std::sqrt(P(i, i) * P(j, j));
      const double rho_c = C(i, j) / std::sqrt(C(i, i) * C(j, j));
      EXPECT_NEAR(rho_p, rho_c, 0.1) << "(" << i << "," << j << ")";
      worst = std::max(worst, std::abs(rho_p - rho_c));
    }
  std::printf("Monte-Carlo (%d runs): diag ratio p %.3f %.3f %.3f  q %.3f %.3f %.3f  v %.3f %.3f %.3f  bg %.3f  ba %.3f;"
              " worst correlation difference %.3f\n",
              kRuns, C(0, 0) / P(0, 0), C(1, 1) / P(1, 1), C(2, 2) / P(2, 2), C(3, 3) / P(3, 3), C(4, 4) / P(4, 4),
              C(5, 5) / P(5, 5), C(6, 6) / P(6, 6), C(7, 7) / P(7, 7), C(8, 8) / P(8, 8), C(9, 9) / P(9, 9),
              C(12, 12) / P(12, 12), worst);
}

}  // namespace
}  // namespace dkvins::imu
