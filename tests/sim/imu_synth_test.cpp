#include "sim/imu_synth.h"

#include <cmath>

#include <gtest/gtest.h>

namespace dkvins::sim {
namespace {

SimOptions Clean(TrajectoryKind kind) {
  SimOptions o;
  o.trajectory = kind;
  o.duration_s = 12.0;
  o.DisableNoise();
  return o;
}

struct NavState {
  Quat q;
  Vec3 p, v;
};

// d/dt (q, p, v) = (q * (0, w/2), v, R a + g).
NavState Deriv(const NavState& x, const Vec3& w, const Vec3& a) {
  NavState d;
  const Quat wq(0.0, 0.5 * w.x(), 0.5 * w.y(), 0.5 * w.z());
  d.q.coeffs() = (x.q * wq).coeffs();
  d.p = x.v;
  d.v = x.q.normalized() * a + GravityW();
  return d;
}
NavState Add(const NavState& x, const NavState& d, double h) {
  NavState y;
  y.q.coeffs() = x.q.coeffs() + h * d.q.coeffs();
  y.p = x.p + h * d.p;
  y.v = x.v + h * d.v;
  return y;
}

TEST(ImuSynth, Rk4IntegrationReproducesGroundTruth) {
  for (TrajectoryKind kind : {TrajectoryKind::kEasy, TrajectoryKind::kAggressive, TrajectoryKind::kLoop}) {
    const SimOptions o = Clean(kind);
    const MotionModel m(o);
    std::vector<GroundTruthState> gt;
    const ImuSamples imu = SynthesizeImu(m, o, &gt);
    ASSERT_EQ(imu.size(), gt.size());
    ASSERT_EQ(imu.size(), 2401u);
    // RK4 with step 2 dt: samples k, k+1 (midpoint), k+2.
    NavState x{gt[0].T_W_B.so3(), gt[0].T_W_B.t(), gt[0].v_W};
    const double h = 2.0 / o.imu_rate_hz;
    const size_t end = 2000;  // 10 s
    for (size_t k = 0; k + 2 <= end; k += 2) {
      const NavState k1 = Deriv(x, imu[k].gyro, imu[k].accel);
      const NavState k2 = Deriv(Add(x, k1, h / 2), imu[k + 1].gyro, imu[k + 1].accel);
      const NavState k3 = Deriv(Add(x, k2, h / 2), imu[k + 1].gyro, imu[k + 1].accel);
      const NavState k4 = Deriv(Add(x, k3, h), imu[k + 2].gyro, imu[k + 2].accel);
      x.q.coeffs() += h / 6 * (k1.q.coeffs() + 2 * k2.q.coeffs() + 2 * k3.q.coeffs() + k4.q.coeffs());
      x.q.normalize();
      x.p += h / 6 * (k1.p + 2 * k2.p + 2 * k3.p + k4.p);
      x.v += h / 6 * (k1.v + 2 * k2.v + 2 * k3.v + k4.v);
    }
    const GroundTruthState& g = gt[end];
    EXPECT_EQ(g.t - gt[0].t, 10'000'000'000);
    EXPECT_LT((x.p - g.T_W_B.t()).norm(), 0.01) << ToString(kind);
    EXPECT_LT((x.v - g.v_W).norm(), 0.005) << ToString(kind);
    EXPECT_LT(so3::Log(Quat(x.q.conjugate() * g.T_W_B.so3())).norm(), 1e-4) << ToString(kind);
    // And the motion was real.
    EXPECT_GT((g.T_W_B.t() - gt[0].T_W_B.t()).norm() + (gt[1000].T_W_B.t() - gt[0].T_W_B.t()).norm(), 0.3);
  }
}

TEST(ImuSynth, AtRestAccelReadsGravityAlongBodyUp) {
  const SimOptions o = Clean(TrajectoryKind::kEasy);
  const MotionModel m(o);
  std::vector<GroundTruthState> gt;
  const ImuSamples imu = SynthesizeImu(m, o, &gt);
  EXPECT_NEAR(imu[0].accel.norm(), 9.81, 1e-9);
  EXPECT_LT(imu[0].gyro.norm(), 1e-12);
  const Vec3 up_B = gt[0].T_W_B.so3().conjugate() * Vec3(0, 0, 1);
  EXPECT_LT((imu[0].accel - 9.81 * up_B).norm(), 1e-9);
  EXPECT_GT(imu[0].accel.x(), 9.0);  // EuRoC: IMU x is up

  SimOptions ng = o;
  ng.imu_gravity = false;
  EXPECT_LT(SynthesizeImu(m, ng)[0].accel.norm(), 1e-12);
}

TEST(ImuSynth, NoiseAndBiasFollowTheDensities) {
  SimOptions o;
  o.duration_s = 60.0;
  o.imu_bias = false;
  const MotionModel m(o);
  SimOptions c = o;
  c.DisableNoise();
  const ImuSamples clean = SynthesizeImu(m, c);
  const ImuSamples noisy = SynthesizeImu(m, o);
  ASSERT_EQ(clean.size(), noisy.size());
  double sg = 0, sa = 0;
  for (size_t i = 0; i < clean.size(); ++i) {
    sg += (noisy[i].gyro - clean[i].gyro).squaredNorm();
    sa += (noisy[i].accel - clean[i].accel).squaredNorm();
  }
  const double n = 3.0 * clean.size();
  EXPECT_NEAR(std::sqrt(sg / n), o.imu_noise_model.gyro_noise_density * std::sqrt(200.0),
              0.03 * o.imu_noise_model.gyro_noise_density * std::sqrt(200.0));
  EXPECT_NEAR(std::sqrt(sa / n), o.imu_noise_model.accel_noise_density * std::sqrt(200.0),
              0.03 * o.imu_noise_model.accel_noise_density * std::sqrt(200.0));

  // Bias random walk: per-step increments with sigma = rw * sqrt(dt); measurements carry the bias.
  SimOptions ob = o;
  ob.imu_bias = true;
  ob.imu_noise = false;
  std::vector<GroundTruthState> gt;
  const ImuSamples biased = SynthesizeImu(m, ob, &gt);
  double dg = 0, da = 0;
  for (size_t i = 1; i < gt.size(); ++i) {
    dg += (gt[i].gyro_bias - gt[i - 1].gyro_bias).squaredNorm();
    da += (gt[i].accel_bias - gt[i - 1].accel_bias).squaredNorm();
    ASSERT_LT((biased[i].gyro - clean[i].gyro - gt[i].gyro_bias).norm(), 1e-12);
    ASSERT_LT((biased[i].accel - clean[i].accel - gt[i].accel_bias).norm(), 1e-12);
  }
  const double nb = 3.0 * (gt.size() - 1);
  EXPECT_NEAR(std::sqrt(dg / nb), ob.imu_noise_model.gyro_random_walk * std::sqrt(0.005),
              0.03 * ob.imu_noise_model.gyro_random_walk * std::sqrt(0.005));
  EXPECT_NEAR(std::sqrt(da / nb), ob.imu_noise_model.accel_random_walk * std::sqrt(0.005),
              0.03 * ob.imu_noise_model.accel_random_walk * std::sqrt(0.005));
  EXPECT_GT(gt[0].accel_bias.norm(), 0.0);
}

TEST(ImuSynth, SampleTimesAreExactNanoseconds) {
  const auto t = SampleTimes(1000, 1.0, 200.0);
  ASSERT_EQ(t.size(), 201u);
  EXPECT_EQ(t[1] - t[0], 5'000'000);
  EXPECT_EQ(t.back(), 1000 + 1'000'000'000);
  const auto c = SampleTimes(1000, 1.0, 20.0);
  ASSERT_EQ(c.size(), 21u);
  EXPECT_EQ(c[3], t[30]);  // camera stamps are IMU stamps
}

}  // namespace
}  // namespace dkvins::sim
