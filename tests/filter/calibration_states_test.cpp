// The filter's calibration states (time offset td, extrinsics T_B_C): their Jacobians against
// central differences (the projection's on the extrinsics, the clone's on td through the IMU
// propagation, a feature's whole stacked Jacobian over every error-state column), the clone
// augmentation's covariance with td, and corrections applied to the calibration.
#include <random>

#include <gtest/gtest.h>

#include "filter/feature_measurement.h"
#include "filter/imu_propagation.h"
#include "filter_test_math.h"
#include "imu/imu_interval.h"

namespace dkvins::filter {
namespace {

using test_math::kT_B_C0;
using test_math::kT_B_C1;
using test_math::PerturbRight;
using test_math::RandomSpd;


// 200 Hz samples of a smooth motion (rates and forces of a hand-held rig).
ImuSamples SmoothSamples(int n) {
  ImuSamples s;
  for (int i = 0; i < n; ++i) {
    const double t = i * 0.005;
    ImuSample m;
    m.t = i * 5'000'000;
    m.gyro = Vec3(0.8 * std::sin(3 * t), -0.5 * std::cos(2 * t), 0.3 + 0.4 * std::sin(5 * t));
    m.accel = Vec3(1.5 * std::cos(4 * t), 0.7 * std::sin(3 * t), 9.81 + 0.5 * std::sin(6 * t));
    s.push_back(m);
  }
  return s;
}

ImuState StartState() {
  ImuState x;
  x.R_W_B = so3::Exp(Vec3(0.1, -0.2, 0.4));
  x.p_W = Vec3(0.3, -1.0, 1.2);
  x.v_W = Vec3(0.8, -0.4, 0.2);
  x.bg = Vec3(0.01, -0.02, 0.005);
  x.ba = Vec3(0.05, 0.02, -0.1);
  return x;
}

ImuState PropagatedTo(const ImuState& x, const ImuSamples& s, Timestamp t) {
  return PropagateImu(x, imu::SamplesInInterval(s, x.t, t), ImuNoise{}).state;
}

TEST(CalibrationStates, ExtrinsicProjectionJacobiansMatchNumericDerivatives) {
  const SE3 T_W_B(Mat3(so3::Exp(Vec3(0.1, -0.2, 0.3))), Vec3(0.5, -0.2, 1.0));
  const Vec3 p_W = T_W_B * (kT_B_C0 * Vec3(0.3, -0.2, 4.0));
  Vec2 z;
  Mat23 Jth, Jp;
  ASSERT_TRUE(ProjectFeature(T_W_B, kT_B_C0, p_W, &z, nullptr, nullptr, nullptr, &Jth, &Jp));
  const double h = 1e-6;
  for (int k = 0; k < 3; ++k) {
    const Vec3 e = Vec3::Unit(k) * h;
    Vec2 zp, zm;
    ProjectFeature(T_W_B, PerturbRight(kT_B_C0, e, Vec3::Zero()), p_W, &zp);
    ProjectFeature(T_W_B, PerturbRight(kT_B_C0, -e, Vec3::Zero()), p_W, &zm);
    EXPECT_LT(((zp - zm) / (2 * h) - Jth.col(k)).norm(), 1e-7) << "extrinsic dtheta " << k;
    ProjectFeature(T_W_B, PerturbRight(kT_B_C0, Vec3::Zero(), e), p_W, &zp);
    ProjectFeature(T_W_B, PerturbRight(kT_B_C0, Vec3::Zero(), -e), p_W, &zm);
    EXPECT_LT(((zp - zm) / (2 * h) - Jp.col(k)).norm(), 1e-7) << "extrinsic dp " << k;
  }
}

// d(pose at t)/dt of the propagated state is (w_B, v_W) at t: the clone's Jacobian on td.
TEST(CalibrationStates, CloneTimeJacobianMatchesTheDerivativeOfThePropagatedPose) {
  const ImuSamples s = SmoothSamples(60);
  const ImuState x0 = StartState();
  for (const Timestamp t : {Timestamp(102'500'000), Timestamp(200'000'000), Timestamp(251'234'567)}) {
    const ImuState x = PropagatedTo(x0, s, t);
    const Vec3 gyro = imu::SamplesInInterval(s, t - 1, t).back().gyro;
    const Vec6 J = CloneTimeJacobian(x, gyro);
    const Timestamp h = 200'000;  // 0.2 ms
    const ImuState xp = PropagatedTo(x0, s, t + h), xm = PropagatedTo(x0, s, t - h);
    const double dt = 2 * ToSeconds(h);
    const Vec3 dth = so3::Log(Mat3(xm.R_W_B.transpose() * xp.R_W_B)) / dt;
    const Vec3 dp = (xp.p_W - xm.p_W) / dt;
    EXPECT_LT((dth - J.head<3>()).norm(), 1e-3 * J.head<3>().norm()) << "t=" << t << " numeric " << dth.transpose()
                                                                      << " analytic " << J.head<3>().transpose();
    EXPECT_LT((dp - J.tail<3>()).norm(), 1e-3 * J.tail<3>().norm()) << "t=" << t;
  }
}

// A feature seen at IMU time t_cam + td: dz/dtd = [J_theta J_p] (w_B, v_W), against propagating
// the IMU to t_cam + td +- h and projecting.
TEST(CalibrationStates, TimeOffsetJacobianOfAMeasurementMatchesTheNumericDerivative) {
  const ImuSamples s = SmoothSamples(60);
  const ImuState x0 = StartState();
  const Timestamp t_cam = 180'000'000, td = -20'000'000;
  const ImuState x = PropagatedTo(x0, s, t_cam + td);
  const SE3 T(x.R_W_B, x.p_W);
  const Vec3 p_W = T * (kT_B_C0 * Vec3(0.4, -0.3, 2.5));
  Vec2 z;
  Mat23 Jth, Jp;
  ASSERT_TRUE(ProjectFeature(T, kT_B_C0, p_W, &z, &Jth, &Jp));
  const Vec6 J = CloneTimeJacobian(x, imu::SamplesInInterval(s, t_cam + td - 1, t_cam + td).back().gyro);
  const Vec2 analytic = Jth * J.head<3>() + Jp * J.tail<3>();
  const Timestamp h = 200'000;
  Vec2 zp, zm;
  const ImuState xp = PropagatedTo(x0, s, t_cam + td + h), xm = PropagatedTo(x0, s, t_cam + td - h);
  ProjectFeature(SE3(xp.R_W_B, xp.p_W), kT_B_C0, p_W, &zp);
  ProjectFeature(SE3(xm.R_W_B, xm.p_W), kT_B_C0, p_W, &zm);
  const Vec2 numeric = (zp - zm) / (2 * ToSeconds(h));
  EXPECT_GT(analytic.norm(), 0.1);  // the image moves (normalized units per second)
  EXPECT_LT((numeric - analytic).norm(), 1e-3 * analytic.norm()) << numeric.transpose() << " vs " << analytic.transpose();
}

FilterState CalibratedState(int clones, std::mt19937& rng) {
  std::normal_distribution<double> g(0, 1);
  FilterState s;
  s.td_in_state = true;
  s.td = -0.02;
  s.T_B_C = {kT_B_C0, kT_B_C1};
  s.extrinsics_in_state = 2;
  s.P = 1e-4 * RandomSpd(kImuDim + s.CalibrationDim(), rng);
  for (int i = 0; i < clones; ++i) {
    s.imu.t = i;
    s.imu.R_W_B = so3::Exp(Vec3(0.05 * g(rng), 0.05 * g(rng), 0.05 * g(rng)));
    s.imu.p_W = Vec3(0.2 * g(rng), 0.3 * i, 0.1 * g(rng));
    s.imu_fej = s.imu;
    Vec6 d;
    d << g(rng), g(rng), g(rng), g(rng), g(rng), g(rng);
    s.AugmentClone(i, d);
  }
  return s;
}

TEST(CalibrationStates, CloneAugmentationCarriesTheTimeOffsetCorrelation) {
  std::mt19937 rng(3);
  FilterState s = CalibratedState(1, rng);
  ASSERT_EQ(s.CloneIndex(1), kImuDim + 1 + 12 + 6);
  const MatX P = s.P;
  const int n = s.dim();
  const Vec6 d(0.1, -0.2, 0.3, 0.5, -0.4, 0.2);
  s.AugmentClone(7, d);
  // The clone is J x with J = [I_6 0 ...] + d e_td^T.
  MatX J = MatX::Zero(n + kCloneDim, n);
  J.topRows(n).setIdentity();
  J.block<kCloneDim, kCloneDim>(n, 0).setIdentity();
  J.block<kCloneDim, 1>(n, s.TdIndex()) = d;
  EXPECT_LT((s.P - J * P * J.transpose()).norm(), 1e-12 * P.norm());
  EXPECT_EQ(s.clones.back().t_cam, 7);
}

// Every column of a feature's stacked H_x (IMU, td, both extrinsics, the clones) against the
// residual's change under the state's own correction (ApplyCorrection).
TEST(CalibrationStates, FeatureJacobianMatchesNumericDerivativesOverTheWholeErrorState) {
  std::mt19937 rng(4);
  const FilterState s = CalibratedState(4, rng);
  const Vec3 p_W(5.0, 0.6, 0.2);
  std::vector<FeatureObservation> obs;
  for (int i = 0; i < 4; ++i)
    for (int c = 0; c < 2; ++c) {
      Vec2 z;
      ASSERT_TRUE(ProjectFeature(s.clones[i].T_W_B, s.T_B_C[c], p_W, &z));
      obs.push_back({i, c, z + Vec2(1e-3 * i, -2e-3 * c)});
    }
  FeatureLinearization f;
  ASSERT_TRUE(LinearizeFeature(s, obs, p_W, false, &f));
  ASSERT_EQ(f.H_x.cols(), s.dim());
  const double h = 1e-6;
  for (int k = 0; k < s.dim(); ++k) {
    VecX dx = VecX::Zero(s.dim());
    dx(k) = h;
    FilterState sp = s, sm = s;
    sp.ApplyCorrection(dx);
    sm.ApplyCorrection(-dx);
    FeatureLinearization fp, fm;
    ASSERT_TRUE(LinearizeFeature(sp, obs, p_W, false, &fp));
    ASSERT_TRUE(LinearizeFeature(sm, obs, p_W, false, &fm));
    const VecX numeric = -(fp.r - fm.r) / (2 * h);  // r = z - h(x)
    EXPECT_LT((numeric - f.H_x.col(k)).norm(), 1e-6) << "column " << k;
  }
  EXPECT_LT(f.H_x.col(s.TdIndex()).norm(), 1e-15);  // td acts through the clones
  EXPECT_GT(f.H_x.middleCols(s.ExtrinsicIndex(1), 6).norm(), 0.1);
}

TEST(CalibrationStates, CorrectionMovesTdAndTheExtrinsicsOnTheRight) {
  std::mt19937 rng(5);
  FilterState s = CalibratedState(1, rng);
  VecX dx = VecX::Zero(s.dim());
  dx(s.TdIndex()) = 0.003;
  dx.segment<3>(s.ExtrinsicIndex(1)) = Vec3(0.01, 0, -0.02);
  dx.segment<3>(s.ExtrinsicIndex(1) + 3) = Vec3(0.001, 0.002, 0.003);
  s.ApplyCorrection(dx);
  EXPECT_NEAR(s.td, -0.017, 1e-15);
  EXPECT_LT((s.T_B_C[0].R() - kT_B_C0.R()).norm(), 1e-15);
  EXPECT_LT((s.T_B_C[1].R() - kT_B_C1.R() * so3::Exp(Vec3(0.01, 0, -0.02))).norm(), 1e-12);
  EXPECT_LT((s.T_B_C[1].t() - kT_B_C1.t() - Vec3(0.001, 0.002, 0.003)).norm(), 1e-15);
}

}  // namespace
}  // namespace dkvins::filter
