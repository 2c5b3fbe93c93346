// FilterState bookkeeping: cloning copies the IMU pose's covariance, marginalization removes
// exactly one clone's rows and columns, corrections reach the right blocks.
#include "filter/filter_state.h"

#include <gtest/gtest.h>

namespace dkvins::filter {
namespace {

TEST(FilterState, CloneCopiesThePoseCovarianceAndMarginalizationRemovesIt) {
  FilterState s;
  MatX A = MatX::Random(kImuDim, kImuDim);
  s.P = A * A.transpose();
  s.imu.p_W = Vec3(1, 2, 3);
  s.imu_fej = s.imu;
  s.AugmentClone();
  ASSERT_EQ(s.dim(), kImuDim + kCloneDim);
  EXPECT_LT((s.P.bottomRightCorner(6, 6) - s.P.topLeftCorner(6, 6)).norm(), 1e-15);
  EXPECT_LT((s.P.block(kImuDim, 0, 6, kImuDim) - s.P.topRows(6).leftCols(kImuDim)).norm(), 1e-15);
  EXPECT_EQ(s.clones.back().T_W_B.t(), Vec3(1, 2, 3));
  s.imu.p_W = Vec3(4, 5, 6);
  s.imu_fej = s.imu;
  s.AugmentClone();
  const MatX P2 = s.P;
  s.MarginalizeClone(0);
  ASSERT_EQ(s.dim(), kImuDim + kCloneDim);
  ASSERT_EQ(s.clones.size(), 1u);
  EXPECT_EQ(s.clones.front().T_W_B.t(), Vec3(4, 5, 6));
  EXPECT_LT((s.P.topLeftCorner(kImuDim, kImuDim) - P2.topLeftCorner(kImuDim, kImuDim)).norm(), 1e-15);
  EXPECT_LT((s.P.bottomRightCorner(6, 6) - P2.bottomRightCorner(6, 6)).norm(), 1e-15);
  EXPECT_LT((s.P.topRightCorner(kImuDim, 6) - P2.topRightCorner(kImuDim, 6)).norm(), 1e-15);
}

TEST(FilterState, CorrectionUpdatesImuAndClonesOnTheRight) {
  FilterState s;
  s.P = MatX::Identity(kImuDim, kImuDim);
  s.imu.R_W_B = so3::Exp(Vec3(0.1, 0.2, 0.3));
  s.imu_fej = s.imu;
  s.AugmentClone();
  VecX dx = VecX::Zero(s.dim());
  dx.segment<3>(kTheta) = Vec3(0.01, 0, 0);
  dx.segment<3>(kBa) = Vec3(0, 0, 0.5);
  dx.segment<3>(kImuDim + 3) = Vec3(0, 1, 0);
  const Mat3 R0 = s.imu.R_W_B;
  s.ApplyCorrection(dx);
  EXPECT_LT((s.imu.R_W_B - R0 * so3::Exp(Vec3(0.01, 0, 0))).norm(), 1e-12);
  EXPECT_EQ(s.imu.ba, Vec3(0, 0, 0.5));
  EXPECT_LT((s.clones[0].T_W_B.t() - Vec3(0, 1, 0)).norm(), 1e-15);
  EXPECT_LT((s.clones[0].T_W_B.R() - R0).norm(), 1e-12);
}

}  // namespace
}  // namespace dkvins::filter
