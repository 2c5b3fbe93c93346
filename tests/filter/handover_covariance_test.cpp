// handover_covariance.h: the window's covariance becomes the filter's start (order, scale,
// floors, the filter's yaw/position gauge) and a bad one falls back to the fixed sigmas.
#include <cmath>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include "core/lie.h"
#include "filter/handover_covariance.h"

namespace dkvins::filter {
namespace {

using backend::Mat15;

// A random positive definite covariance in state_covariance.h order (dp, dtheta, dv, dbg, dba).
Mat15 RandomWindowCovariance() {
  std::srand(3);
  const Mat15 A = Mat15::Random() * 0.01;
  return A * A.transpose() + Mat15::Identity() * 1e-4;
}

TEST(HandoverCovariance, IdentityRotationAndUnitScaleKeepTheWindowsTiltVelocityAndBiasBlocks) {
  MsckfOptions o;
  o.init_window_covariance_scale = 1.0;
  o.init_min_roll_pitch_sigma_rad = o.init_min_velocity_sigma = 1e-9;
  o.init_min_gyro_bias_sigma = o.init_min_accel_bias_sigma = 1e-9;
  const Mat15 W = RandomWindowCovariance();
  const Mat15 P = HandoverCovariance(Mat3::Identity(), W, o);
  // Filter order: dtheta [0,3), dp [3,6); the window's dtheta is [3,6).
  EXPECT_NEAR(P(0, 0), W(3, 3), 1e-15);
  EXPECT_NEAR(P(0, 1), W(3, 4), 1e-15);
  EXPECT_NEAR(P(0, 6), W(3, 6), 1e-15);   // roll with velocity x
  EXPECT_NEAR(P(1, 13), W(4, 13), 1e-15);  // pitch with accel bias y
  const Eigen::Matrix<double, 9, 9> speed_bias = P.block<9, 9>(6, 6), window_speed_bias = W.block<9, 9>(6, 6);
  EXPECT_TRUE(speed_bias.isApprox(window_speed_bias, 1e-14));
  // Gauge: yaw and position the filter's sigmas, uncorrelated with the rest.
  EXPECT_NEAR(P(2, 2), o.init_yaw_sigma_rad * o.init_yaw_sigma_rad, 1e-15);
  EXPECT_NEAR(P(4, 4), o.init_position_sigma_m * o.init_position_sigma_m, 1e-15);
  for (int j = 0; j < 15; ++j) {
    if (j != 2) {
      EXPECT_EQ(P(2, j), 0.0) << j;
    }
    if (j != 3) {
      EXPECT_EQ(P(3, j), 0.0) << j;
    }
  }
}

TEST(HandoverCovariance, ScaleMultipliesTheVariancesAndFloorsRaiseTooSmallSigmas) {
  MsckfOptions o;
  o.init_window_covariance_scale = 4.0;
  o.init_min_roll_pitch_sigma_rad = o.init_min_velocity_sigma = o.init_min_gyro_bias_sigma = 1e-9;
  o.init_min_accel_bias_sigma = 0.5;  // above every window sigma
  const Mat15 W = RandomWindowCovariance();
  const Mat15 P = HandoverCovariance(Mat3::Identity(), W, o);
  EXPECT_NEAR(P(7, 7), 4.0 * W(7, 7), 1e-15);
  EXPECT_NEAR(P(6, 9), 4.0 * W(6, 9), 1e-15);
  for (int i = 12; i < 15; ++i) EXPECT_NEAR(P(i, i), 0.25, 1e-15);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Mat15>(P).eigenvalues().minCoeff(), 0.0);
}

TEST(HandoverCovariance, YawGaugeIsAboutTheWorldVerticalForATiltedBody) {
  MsckfOptions o;
  const Mat3 R = so3::Exp(Vec3(0.4, -0.7, 1.1));
  const Mat15 P = HandoverCovariance(R, RandomWindowCovariance(), o);
  // The body-frame rotation block seen about world axes: z has the yaw sigma, uncorrelated.
  const Mat3 P_W = R * P.topLeftCorner<3, 3>() * R.transpose();
  EXPECT_NEAR(P_W(2, 2), o.init_yaw_sigma_rad * o.init_yaw_sigma_rad, 1e-15);
  EXPECT_NEAR(P_W(0, 2), 0.0, 1e-15);
  EXPECT_NEAR(P_W(1, 2), 0.0, 1e-15);
}

TEST(HandoverCovariance, MissingNonFiniteOrIndefiniteWindowCovarianceGivesTheFixedOne) {
  MsckfOptions o;
  const Mat3 R = so3::Exp(Vec3(0.1, 0.2, 0.3));
  const Mat15 fixed = FixedHandoverCovariance(R, o);
  EXPECT_TRUE(HandoverCovariance(R, std::nullopt, o).isApprox(fixed));
  Mat15 nan = RandomWindowCovariance();
  nan(5, 5) = std::nan("");
  EXPECT_TRUE(HandoverCovariance(R, nan, o).isApprox(fixed));
  Mat15 indefinite = RandomWindowCovariance();
  indefinite(9, 9) = -1.0;
  EXPECT_TRUE(HandoverCovariance(R, indefinite, o).isApprox(fixed));
  // The fixed one: roll/pitch/yaw sigmas about world axes.
  const Mat3 P_W = R * fixed.topLeftCorner<3, 3>() * R.transpose();
  EXPECT_NEAR(std::sqrt(P_W(0, 0)), o.init_roll_pitch_sigma_rad, 1e-12);
  EXPECT_NEAR(std::sqrt(P_W(2, 2)), o.init_yaw_sigma_rad, 1e-12);
  EXPECT_NEAR(std::sqrt(fixed(14, 14)), o.init_accel_bias_sigma, 1e-12);
}

}  // namespace
}  // namespace dkvins::filter
