// The filter's IMU propagation: Phi of one step and of an interval against central differences
// of the nominal propagation, the process noise's structure, and the FEJ transition mapping the
// unobservable directions (yaw, global position) onto themselves.
#include "filter/imu_propagation.h"

#include <random>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

namespace dkvins::filter {
namespace {

// Error d with b == a.Plus(d) (the filter_state.h convention).
Eigen::Matrix<double, 15, 1> Minus(const ImuState& b, const ImuState& a) {
  Eigen::Matrix<double, 15, 1> d;
  d << so3::Log(Mat3(a.R_W_B.transpose() * b.R_W_B)), b.p_W - a.p_W, b.v_W - a.v_W, b.bg - a.bg, b.ba - a.ba;
  return d;
}

ImuState RandomState(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  auto v = [&] { return Vec3(n(rng), n(rng), n(rng)); };
  ImuState x;
  x.R_W_B = so3::Exp(v());
  x.p_W = v();
  x.v_W = v();
  x.bg = 0.01 * v();
  x.ba = 0.1 * v();
  return x;
}

ImuSamples RandomSamples(std::mt19937& rng, int n, Timestamp t0) {
  std::normal_distribution<double> g(0, 1);
  ImuSamples s;
  for (int i = 0; i < n; ++i) {
    ImuSample m;
    m.t = t0 + i * 5'000'000;
    m.gyro = Vec3(g(rng), g(rng), g(rng));
    m.accel = Vec3(g(rng), g(rng), 9.81 + g(rng));
    s.push_back(m);
  }
  return s;
}

Mat15 NumericPhi(const ImuState& x, const ImuSamples& samples, const ImuNoise& noise) {
  Mat15 J;
  const double h = 1e-6;
  const ImuState y0 = PropagateImu(x, samples, noise).state;
  for (int k = 0; k < 15; ++k) {
    Eigen::Matrix<double, 15, 1> d = Eigen::Matrix<double, 15, 1>::Zero();
    d(k) = h;
    const ImuState yp = PropagateImu(x.Plus(d), samples, noise).state;
    const ImuState ym = PropagateImu(x.Plus(-d), samples, noise).state;
    J.col(k) = (Minus(yp, y0) - Minus(ym, y0)) / (2 * h);
  }
  return J;
}

TEST(ImuPropagation, OneStepPhiMatchesNumericJacobian) {
  std::mt19937 rng(1);
  const ImuNoise noise;
  for (int trial = 0; trial < 5; ++trial) {
    const ImuState x = RandomState(rng);
    const ImuSamples s = RandomSamples(rng, 2, 0);
    const Mat15 Phi = PropagateImu(x, s, noise).Phi;
    const Mat15 num = NumericPhi(x, s, noise);
    EXPECT_LT((Phi - num).cwiseAbs().maxCoeff(), 1e-7) << "analytic\n" << Phi << "\nnumeric\n" << num;
  }
}

TEST(ImuPropagation, IntervalPhiMatchesNumericJacobian) {
  std::mt19937 rng(2);
  const ImuNoise noise;
  const ImuState x = RandomState(rng);
  const ImuSamples s = RandomSamples(rng, 11, 0);  // 50 ms: one camera interval at 20 Hz
  const Mat15 Phi = PropagateImu(x, s, noise).Phi;
  const Mat15 num = NumericPhi(x, s, noise);
  EXPECT_LT((Phi - num).cwiseAbs().maxCoeff(), 1e-6) << "analytic\n" << Phi << "\nnumeric\n" << num;
}

TEST(ImuPropagation, ProcessNoiseIsSymmetricPositiveAndGrowsWithTheInterval) {
  std::mt19937 rng(3);
  const ImuNoise noise;
  const ImuState x = RandomState(rng);
  const ImuSamples s = RandomSamples(rng, 21, 0);
  const Mat15 Q10 = PropagateImu(x, ImuSamples(s.begin(), s.begin() + 11), noise).Q;
  const Mat15 Q20 = PropagateImu(x, s, noise).Q;
  EXPECT_LT((Q20 - Q20.transpose()).norm(), 1e-15);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Mat15>(Q20).eigenvalues().minCoeff(), 0.0);
  // Bias random walk: variance rw^2 * T exactly.
  EXPECT_NEAR(Q20(kBg, kBg), noise.gyro_random_walk * noise.gyro_random_walk * 0.1, 1e-15);
  EXPECT_NEAR(Q20(kBa, kBa), noise.accel_random_walk * noise.accel_random_walk * 0.1, 1e-15);
  // The attitude noise grows ~linearly with time: gyro density^2 * T per axis.
  const double sg2 = noise.gyro_noise_density * noise.gyro_noise_density;
  EXPECT_NEAR(Q10.block(kTheta, kTheta, 3, 3).trace() / 3, sg2 * 0.05, 0.2 * sg2 * 0.05);
  EXPECT_NEAR(Q20.block(kTheta, kTheta, 3, 3).trace() / 3, sg2 * 0.1, 0.2 * sg2 * 0.1);
}

TEST(ImuPropagation, FirstEstimatePhiMapsTheUnobservableDirectionsOntoThemselves) {
  std::mt19937 rng(4);
  const ImuNoise noise;
  const ImuState fej_start = RandomState(rng);
  // The update moved the estimate away from its first estimate before this propagation.
  Eigen::Matrix<double, 15, 1> d;
  for (int i = 0; i < 15; ++i) d(i) = 0.05 * std::normal_distribution<double>(0, 1)(rng);
  const ImuState start = fej_start.Plus(d);
  const ImuSamples s = RandomSamples(rng, 11, 0);
  ImuPropagation p = PropagateImu(start, s, noise);
  const Eigen::Matrix<double, 15, 4> N0 = ImuNullspace(fej_start), N1 = ImuNullspace(p.state);
  EXPECT_GT((p.Phi * N0 - N1).norm(), 1e-3);  // the plain transition does not
  ApplyFirstEstimates(fej_start, p.state, &p.Phi);
  EXPECT_LT((p.Phi * N0 - N1).norm(), 1e-9) << p.Phi * N0 - N1;
}

TEST(ImuPropagation, NullspaceIsTheYawAndTranslationOfTheWorld) {
  std::mt19937 rng(5);
  const ImuState x = RandomState(rng);
  const double a = 1e-6;
  // Rotating the world about z by a: R' = Rz R, p' = Rz p, v' = Rz v.
  const Mat3 Rz = so3::Exp(Vec3(0, 0, a));
  ImuState y = x;
  y.R_W_B = Rz * x.R_W_B;
  y.p_W = Rz * x.p_W;
  y.v_W = Rz * x.v_W;
  EXPECT_LT((Minus(y, x) / a - ImuNullspace(x).col(3)).norm(), 1e-5);
}

}  // namespace
}  // namespace dkvins::filter
