// Jacobians and residuals of the estimator's prior and stationary factors.
#include <random>

#include <gtest/gtest.h>

#include "backend/parameter_blocks.h"
#include "backend/pose_prior_factor.h"
#include "backend/speed_bias_prior_factor.h"
#include "backend/stationary_factors.h"
#include "factor_jacobian_check.h"

namespace dkvins::backend {
namespace {

std::vector<double> RandomPose(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  const SE3 T(so3::ExpQuat(Vec3(n(rng), n(rng), n(rng))), Vec3(n(rng), n(rng), n(rng)));
  std::vector<double> b(7);
  PoseToBlock(T, b.data());
  return b;
}

TEST(PosePriorFactor, ZeroAtPriorAndJacobiansMatchNumeric) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 10; ++trial) {
    const std::vector<double> p0 = RandomPose(rng);
    const SE3 T0 = PoseFromBlock(p0.data());
    PosePriorFactor f(T0, 0.01, 0.1, 0.02);
    double r[6];
    const double* params[] = {p0.data()};
    ASSERT_TRUE(f.Evaluate(params, r, nullptr));
    EXPECT_LT(Eigen::Map<Vec6>(r).norm(), 1e-12);
    test::ExpectJacobiansMatchNumeric(f, {RandomPose(rng)}, 1e-5);
  }
}

TEST(PosePriorFactor, YawErrorLandsInTheYawResidual) {
  const SE3 T0(so3::ExpQuat(Vec3(0.1, -0.2, 0.3)), Vec3(1, 2, 3));
  PosePriorFactor f(T0, 1.0, 1.0, 0.5);
  const SE3 T(so3::ExpQuat(Vec3(0, 0, 0.01)) * T0.so3(), T0.t());  // 0.01 rad about world z
  std::vector<double> b(7);
  PoseToBlock(T, b.data());
  double r[6];
  const double* params[] = {b.data()};
  ASSERT_TRUE(f.Evaluate(params, r, nullptr));
  EXPECT_NEAR(r[5], 0.01 / 0.5, 1e-9);
  EXPECT_NEAR(r[3], 0.0, 1e-9);
  EXPECT_NEAR(r[4], 0.0, 1e-9);
}

TEST(SpeedBiasPriorFactor, WeightsAndJacobian) {
  Eigen::Matrix<double, 9, 1> mean;
  mean << 1, 2, 3, 0.01, 0.02, 0.03, 0.1, 0.2, 0.3;
  SpeedBiasPriorFactor f(mean, 0.5, 0.01, 0.1);
  std::vector<double> x = {1.5, 2, 3, 0.01, 0.03, 0.03, 0.1, 0.2, 0.1};
  double r[9];
  const double* params[] = {x.data()};
  ASSERT_TRUE(f.Evaluate(params, r, nullptr));
  EXPECT_NEAR(r[0], 1.0, 1e-12);   // 0.5 / 0.5
  EXPECT_NEAR(r[4], 1.0, 1e-9);    // 0.01 / 0.01
  EXPECT_NEAR(r[8], -2.0, 1e-9);   // -0.2 / 0.1
  test::ExpectJacobiansMatchNumeric(f, {x});
}

TEST(ZeroVelocityFactor, ResidualAndJacobian) {
  ZeroVelocityFactor f(0.01);
  std::vector<double> sb = {0.02, -0.01, 0.005, 0.1, 0.1, 0.1, 0.2, 0.2, 0.2};
  double r[3];
  const double* params[] = {sb.data()};
  ASSERT_TRUE(f.Evaluate(params, r, nullptr));
  EXPECT_NEAR(r[0], 2.0, 1e-12);
  EXPECT_NEAR(r[1], -1.0, 1e-12);
  test::ExpectJacobiansMatchNumeric(f, {sb});
}

TEST(ZeroMotionFactor, ZeroForEqualPosesAndJacobiansMatchNumeric) {
  std::mt19937 rng(5);
  ZeroMotionFactor f(0.002, 0.003);
  for (int trial = 0; trial < 10; ++trial) {
    const std::vector<double> a = RandomPose(rng);
    double r[6];
    const double* same[] = {a.data(), a.data()};
    ASSERT_TRUE(f.Evaluate(same, r, nullptr));
    EXPECT_LT(Eigen::Map<Vec6>(r).norm(), 1e-12);
    // Nearby second pose (the regime the factor works in) and a far one.
    std::vector<double> b = a;
    const double d[6] = {0.01, -0.02, 0.005, 0.02, -0.01, 0.03};
    PoseManifold().Plus(a.data(), d, b.data());
    test::ExpectJacobiansMatchNumeric(f, {a, b}, 1e-5);
    test::ExpectJacobiansMatchNumeric(f, {a, RandomPose(rng)}, 1e-5);
  }
}

}  // namespace
}  // namespace dkvins::backend
