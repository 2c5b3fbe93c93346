#include "imu/preintegration.h"

#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>

#include <gtest/gtest.h>

#include "core/error.h"
#include "imu/analytic_imu_trajectory.h"

namespace dkvins::imu {
namespace {

using test::AnalyticImuTrajectory;

constexpr Timestamp kT0 = 1'000'000'000;          // 1 s
constexpr Timestamp kT1 = kT0 + 1'000'000'000;    // 1 s interval
constexpr Timestamp kStep200Hz = 5'000'000;

Preintegration Integrate(const ImuSamples& s, const Vec3& bg, const Vec3& ba) {
  Preintegration p(bg, ba, ImuNoise{});
  p.Add(s);
  return p;
}

struct MotionErrors {
  double rot, vel, pos;
};

MotionErrors RelativeMotionErrors(const AnalyticImuTrajectory& traj, Timestamp step) {
  const Preintegration p = Integrate(traj.Samples(kT0, kT1, step), traj.bg, traj.ba);
  const NavState si = traj.State(kT0), sj = traj.State(kT1);
  const double T = ToSeconds(kT1 - kT0);
  const Mat3 Ri = si.T_W_B.R();
  const Mat3 dR = Ri.transpose() * sj.T_W_B.R();
  const Vec3 dv = Ri.transpose() * (sj.v_W - si.v_W - traj.g * T);
  const Vec3 dp = Ri.transpose() * (sj.T_W_B.t() - si.T_W_B.t() - si.v_W * T - 0.5 * traj.g * T * T);
  EXPECT_NEAR(p.dt(), T, 1e-12);
  return {so3::Log(Mat3(dR.transpose() * p.delta_q().toRotationMatrix())).norm(), (p.delta_v() - dv).norm(),
          (p.delta_p() - dp).norm()};
}

TEST(Preintegration, ReproducesAnalyticRelativeMotion) {
  const AnalyticImuTrajectory traj;
  const MotionErrors e200 = RelativeMotionErrors(traj, kStep200Hz);
  const MotionErrors e400 = RelativeMotionErrors(traj, kStep200Hz / 2);
  // Midpoint integration over 1 s at 200 Hz of a motion with ~0.5 rad/s and ~2 m/s^2.
  EXPECT_LT(e200.rot, 4e-6);
  EXPECT_LT(e200.vel, 2.5e-5);
  EXPECT_LT(e200.pos, 2.5e-5);
  // Second-order convergence: halving the step cuts the error by about 4.
  EXPECT_LT(e400.rot, 0.35 * e200.rot);
  EXPECT_LT(e400.vel, 0.35 * e200.vel);
  EXPECT_LT(e400.pos, 0.35 * e200.pos);
  std::printf("relative motion error 200 Hz: rot %.3g rad, vel %.3g m/s, pos %.3g m; 400 Hz: %.3g %.3g %.3g\n",
              e200.rot, e200.vel, e200.pos, e400.rot, e400.vel, e400.pos);
}

TEST(Preintegration, PredictAndEvaluateAgreeWithTruth) {
  const AnalyticImuTrajectory traj;
  const Preintegration p = Integrate(traj.Samples(kT0, kT1, kStep200Hz / 4), traj.bg, traj.ba);
  const NavState si = traj.State(kT0), sj = traj.State(kT1);
  const NavState pj = p.Predict(si, traj.g);
  EXPECT_LT((pj.T_W_B.t() - sj.T_W_B.t()).norm(), 1e-5);
  EXPECT_LT((pj.v_W - sj.v_W).norm(), 2e-5);
  EXPECT_LT(so3::Log(Quat(pj.T_W_B.so3().conjugate() * sj.T_W_B.so3())).norm(), 2e-6);
  EXPECT_EQ(pj.bg, si.bg);
  EXPECT_EQ(pj.ba, si.ba);
  const Vec15 r = p.Evaluate(si, sj, traj.g);
  EXPECT_LT(r.norm(), 3e-5) << r.transpose();
  // The residual of the prediction itself is zero (Predict and Evaluate are consistent).
  EXPECT_LT(p.Evaluate(si, pj, traj.g).norm(), 1e-12);
  // A wrong end state gives a clearly non-zero residual.
  NavState bad = sj;
  bad.T_W_B.t().x() += 0.1;
  EXPECT_GT(p.Evaluate(si, bad, traj.g).segment<3>(kIdxP).norm(), 0.09);
}

// d(dp, dphi, dv) / d(bg, ba) against central differences of fresh integrations.
TEST(Preintegration, BiasJacobiansMatchNumeric) {
  const AnalyticImuTrajectory traj;
  const ImuSamples samples = traj.Samples(kT0, kT1, kStep200Hz);
  const Vec3 bg0 = traj.bg + Vec3(0.002, -0.001, 0.003), ba0 = traj.ba + Vec3(-0.02, 0.03, 0.01);
  const Preintegration p = Integrate(samples, bg0, ba0);
  const double eps = 1e-6;
  Eigen::Matrix<double, 9, 6> Jn;
  for (int k = 0; k < 6; ++k) {
    Vec3 dbg = Vec3::Zero(), dba = Vec3::Zero();
    (k < 3 ? dbg(k) : dba(k - 3)) = eps;
    const Preintegration pp = Integrate(samples, bg0 + dbg, ba0 + dba);
    const Preintegration pm = Integrate(samples, bg0 - dbg, ba0 - dba);
    Jn.block<3, 1>(0, k) = (pp.delta_p() - pm.delta_p()) / (2 * eps);
    Jn.block<3, 1>(3, k) = so3::Log(Quat(pm.delta_q().conjugate() * pp.delta_q())) / (2 * eps);
    Jn.block<3, 1>(6, k) = (pp.delta_v() - pm.delta_v()) / (2 * eps);
  }
  const Eigen::Matrix<double, 9, 6> Ja = p.bias_jacobian().topRows<9>();
  EXPECT_LT((Ja - Jn).norm(), 1e-6 * Jn.norm()) << "analytic\n" << Ja << "\nnumeric\n" << Jn;
  // dR does not depend on ba; bias rows are the identity.
  EXPECT_LT((p.bias_jacobian().block<3, 3>(kIdxR, 3).norm()), 1e-15);
  EXPECT_TRUE(p.bias_jacobian().bottomRows<6>().isIdentity());
  EXPECT_GT(Jn.norm(), 0.1);  // non-trivial
}

TEST(Preintegration, FirstOrderCorrectionApproximatesReintegration) {
  const AnalyticImuTrajectory traj;
  const ImuSamples samples = traj.Samples(kT0, kT1, kStep200Hz);
  const Preintegration p = Integrate(samples, traj.bg, traj.ba);
  for (double scale : {1e-3, 1e-2}) {
    const Vec3 bg = traj.bg + scale * Vec3(1, -2, 1.5), ba = traj.ba + scale * 10 * Vec3(-1, 1, 2);
    const PreintegratedDeltas c = p.Corrected(bg, ba);
    const Preintegration fresh = Integrate(samples, bg, ba);
    const double change = (fresh.delta_p() - p.delta_p()).norm();
    // First order: the remaining error is second order, much smaller than the change itself.
    EXPECT_LT((c.dp - fresh.delta_p()).norm(), (0.05 * change + 1e-12)) << scale;
    EXPECT_LT((c.dv - fresh.delta_v()).norm(), 0.05 * (fresh.delta_v() - p.delta_v()).norm()) << scale;
    EXPECT_LT(so3::Log(Quat(c.dq.conjugate() * fresh.delta_q())).norm(),
              0.05 * so3::Log(Quat(p.delta_q().conjugate() * fresh.delta_q())).norm()) << scale;
  }
}

TEST(Preintegration, RepropagationEqualsFreshIntegration) {
  const AnalyticImuTrajectory traj;
  const ImuSamples samples = traj.Samples(kT0, kT1, kStep200Hz);
  Preintegration p = Integrate(samples, Vec3::Zero(), Vec3::Zero());
  const Vec3 bg(0.05, -0.03, 0.02), ba(0.3, -0.2, 0.4);
  EXPECT_TRUE(p.NeedsRepropagation(bg, ba));
  p.Repropagate(bg, ba);
  const Preintegration fresh = Integrate(samples, bg, ba);
  EXPECT_EQ(p.bg_lin(), bg);
  EXPECT_EQ(p.ba_lin(), ba);
  EXPECT_LT((p.delta_p() - fresh.delta_p()).norm(), 1e-14);
  EXPECT_LT((p.delta_v() - fresh.delta_v()).norm(), 1e-14);
  EXPECT_LT((p.delta_q().coeffs() - fresh.delta_q().coeffs()).norm(), 1e-15);
  EXPECT_LT((p.covariance() - fresh.covariance()).norm(), 1e-15 * fresh.covariance().norm());
  EXPECT_LT((p.bias_jacobian() - fresh.bias_jacobian()).norm(), 1e-12);
  EXPECT_LT((p.sqrt_information() - fresh.sqrt_information()).norm(), 1e-9 * fresh.sqrt_information().norm());
  EXPECT_NEAR(p.dt(), fresh.dt(), 1e-15);
  EXPECT_FALSE(p.NeedsRepropagation(bg, ba));
}

// Dropping the keyframe between two intervals: appending the second interval's samples to the
// first (their shared end sample is an exact duplicate, ignored) equals integrating the union.
TEST(Preintegration, AppendingNextIntervalEqualsWholeInterval) {
  const AnalyticImuTrajectory traj;
  const Timestamp tm = kT0 + 400'000'000;
  Preintegration first = Integrate(traj.Samples(kT0, tm, kStep200Hz), traj.bg, traj.ba);
  const Preintegration second = Integrate(traj.Samples(tm, kT1, kStep200Hz), traj.bg, traj.ba);
  const Preintegration whole = Integrate(traj.Samples(kT0, kT1, kStep200Hz), traj.bg, traj.ba);
  first.Add(second.samples());
  EXPECT_EQ(first.num_skipped(), 0);
  EXPECT_EQ(first.t1(), kT1);
  EXPECT_LT((first.delta_p() - whole.delta_p()).norm(), 1e-14);
  EXPECT_LT((first.delta_q().coeffs() - whole.delta_q().coeffs()).norm(), 1e-15);
  EXPECT_LT((first.covariance() - whole.covariance()).norm(), 1e-12 * whole.covariance().norm());
}

TEST(Preintegration, NeedsRepropagationUsesThresholds) {
  ImuPreintegrationOptions opt;
  opt.repropagate_gyro_bias_threshold = 0.01;
  opt.repropagate_accel_bias_threshold = 0.1;
  Preintegration p(Vec3::Zero(), Vec3::Zero(), ImuNoise{}, opt);
  EXPECT_FALSE(p.NeedsRepropagation(Vec3(0.009, 0, 0), Vec3(0, 0.09, 0)));
  EXPECT_TRUE(p.NeedsRepropagation(Vec3(0.011, 0, 0), Vec3::Zero()));
  EXPECT_TRUE(p.NeedsRepropagation(Vec3::Zero(), Vec3(0, 0, -0.11)));
}

TEST(Preintegration, SkipsNonFiniteOutOfOrderAndDuplicateSamples) {
  const AnalyticImuTrajectory traj;
  const ImuSamples clean = traj.Samples(kT0, kT1, kStep200Hz);
  ImuSamples dirty;
  for (size_t k = 0; k < clean.size(); ++k) {
    dirty.push_back(clean[k]);
    if (k == 10) {
      ImuSample nan = clean[k];
      nan.t += 1000;
      nan.gyro.y() = std::numeric_limits<double>::quiet_NaN();
      dirty.push_back(nan);
    }
    if (k == 20) dirty.push_back(clean[k]);  // exact duplicate: silently ignored
    if (k == 30) dirty.push_back(clean[k - 3]);  // goes back in time
    if (k == 40) {
      ImuSample dup = clean[k];
      dup.accel.x() += 1.0;  // same time, different value
      dirty.push_back(dup);
    }
    if (k == 50) {
      ImuSample huge = clean[k];
      huge.t += 1000;
      huge.accel.z() = 1e6;
      dirty.push_back(huge);
    }
  }
  const Preintegration a = Integrate(clean, traj.bg, traj.ba);
  const Preintegration b = Integrate(dirty, traj.bg, traj.ba);
  EXPECT_EQ(b.num_skipped(), 4);
  EXPECT_EQ(b.samples().size(), clean.size());
  EXPECT_TRUE(b.diagnostics().Contains("non-finite"));
  EXPECT_TRUE(b.diagnostics().Contains("before the previous sample"));
  EXPECT_TRUE(b.diagnostics().Contains("duplicate timestamp"));
  EXPECT_TRUE(b.diagnostics().Contains("implausibly large"));
  EXPECT_EQ(b.diagnostics().NumWarnings(), 4);
  EXPECT_LT((a.delta_p() - b.delta_p()).norm(), 1e-15);
  EXPECT_LT((a.delta_q().coeffs() - b.delta_q().coeffs()).norm(), 1e-15);
  EXPECT_TRUE(b.covariance().allFinite());
}

TEST(Preintegration, EmptyAndSingleSampleAreIdentity) {
  Preintegration p(Vec3::Zero(), Vec3::Zero(), ImuNoise{});
  EXPECT_EQ(p.dt(), 0.0);
  EXPECT_TRUE(p.sqrt_information().allFinite());
  ImuSample s;
  s.t = 42;
  s.accel = Vec3(0, 0, 9.81);
  p.Add(s);
  EXPECT_EQ(p.t0(), 42);
  EXPECT_EQ(p.t1(), 42);
  EXPECT_EQ(p.dt(), 0.0);
  EXPECT_TRUE(p.delta_p().isZero());
  EXPECT_TRUE(p.sqrt_information().allFinite());
  NavState i;
  i.v_W = Vec3(1, 2, 3);
  const NavState j = p.Predict(i);
  EXPECT_EQ(j.v_W, i.v_W);
  EXPECT_LT(p.Evaluate(i, j).norm(), 1e-15);
}

TEST(Preintegration, CovarianceIsSymmetricPositiveAndGrows) {
  const AnalyticImuTrajectory traj;
  const ImuSamples s = traj.Samples(kT0, kT1, kStep200Hz);
  Preintegration p(traj.bg, traj.ba, ImuNoise{});
  double last_trace = 0;
  for (const ImuSample& x : s) {
    p.Add(x);
    const double tr = p.covariance().trace();
    EXPECT_GE(tr, last_trace);
    last_trace = tr;
  }
  EXPECT_LT((p.covariance() - p.covariance().transpose()).norm(), 1e-20);
  Eigen::SelfAdjointEigenSolver<Mat15> es(p.covariance());
  EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);
  // S^T S = P^-1.
  const Mat15 S = p.sqrt_information();
  EXPECT_LT((S * p.covariance() * S.transpose() - Mat15::Identity()).norm(), 1e-8);
  // Bias block is the random walk: sigma^2 T.
  const ImuNoise n;
  EXPECT_NEAR(p.covariance()(kIdxBg, kIdxBg), n.gyro_random_walk * n.gyro_random_walk * 1.0, 1e-20);
  EXPECT_NEAR(p.covariance()(kIdxBa, kIdxBa), n.accel_random_walk * n.accel_random_walk * 1.0, 1e-15);
  // Rotation block ~ sigma_g^2 T for small rotation rates.
  const double var_g = n.gyro_noise_density * n.gyro_noise_density;
  EXPECT_NEAR((p.covariance().block<3, 3>(kIdxR, kIdxR).trace() / 3), var_g, 0.05 * var_g);
}

TEST(Preintegration, RejectsBadConfiguration) {
  ImuNoise bad_noise;
  bad_noise.gyro_noise_density = -1;
  EXPECT_THROW(Preintegration(Vec3::Zero(), Vec3::Zero(), bad_noise), ConfigError);
  ImuPreintegrationOptions bad;
  bad.max_sample_gap_s = 0;
  EXPECT_FALSE(bad.Check().empty());
  EXPECT_THROW(Preintegration(Vec3::Zero(), Vec3::Zero(), ImuNoise{}, bad), ConfigError);
  EXPECT_THROW(Preintegration(Vec3::Constant(std::nan("")), Vec3::Zero(), ImuNoise{}), Error);
}

TEST(ImuPreintegrationOptions, DefaultsValidAndRoundTrip) {
  ImuPreintegrationOptions o;
  EXPECT_EQ(o.Check(), "");
  o.repropagate_gyro_bias_threshold = 0.02;
  o.max_sample_gap_s = 0.2;
  YAML::Node n;
  o.Save(n);
  ImuPreintegrationOptions back;
  back.Load(ConfigNode::LoadString(ToYamlString(n), "imu.yaml"));
  EXPECT_EQ(back.repropagate_gyro_bias_threshold, 0.02);
  EXPECT_EQ(back.max_sample_gap_s, 0.2);
  EXPECT_EQ(back.max_accel_norm, o.max_accel_norm);
  EXPECT_THROW(back.Load(ConfigNode::LoadString("max_sample_gap_s: -1\n", "imu.yaml")), ConfigError);
  EXPECT_THROW(back.Load(ConfigNode::LoadString("max_sample_gapp: 1\n", "imu.yaml")), ConfigError);
}

TEST(Preintegration, GapIsReported) {
  Preintegration p(Vec3::Zero(), Vec3::Zero(), ImuNoise{});
  ImuSample a, b;
  a.t = 0;
  b.t = FromSeconds(0.5);
  p.Add(a);
  p.Add(b);
  EXPECT_TRUE(p.diagnostics().Contains("gap"));
  EXPECT_NEAR(p.dt(), 0.5, 1e-15);
}

}  // namespace
}  // namespace dkvins::imu
