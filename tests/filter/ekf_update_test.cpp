// EKF update pieces: chi-square quantiles against tabulated values, QR compression keeping the
// information, and the Joseph update against the textbook Kalman form.
#include "filter/ekf_update.h"

#include <random>

#include <Eigen/Eigenvalues>

#include <gtest/gtest.h>

#include "filter_test_math.h"

namespace dkvins::filter {
namespace {

using test_math::RandomGaussian;
using test_math::RandomSpd;

TEST(EkfUpdate, ChiSquareQuantilesMatchTables) {
  EXPECT_NEAR(ChiSquareQuantile(1, 0.95), 3.8415, 1e-3);
  EXPECT_NEAR(ChiSquareQuantile(2, 0.95), 5.9915, 1e-3);
  EXPECT_NEAR(ChiSquareQuantile(7, 0.95), 14.067, 1e-3);
  EXPECT_NEAR(ChiSquareQuantile(30, 0.95), 43.773, 1e-3);
  EXPECT_NEAR(ChiSquareQuantile(120, 0.975), 152.21, 1e-2);
  EXPECT_NEAR(ChiSquareQuantile(120, 0.025), 91.573, 1e-2);
}

TEST(EkfUpdate, NormalEquationsOfFewerRowsThanColumnsCompressToRowsWithTheSameInformation) {
  // The MSCKF update compresses its features' normal equations (null_space_information.h) also
  // when they come from fewer rows than columns: rank-deficient, one column unused.
  std::mt19937 rng(2);
  MatX H = RandomGaussian(20, 45, rng);
  const VecX r = RandomGaussian(20, 1, rng);
  H.col(17).setZero();
  const MatX A = H.transpose() * H;
  const VecX b = H.transpose() * r;
  MatX Hc;
  VecX rc;
  CompressNormalEquations(MatX(A.triangularView<Eigen::Lower>()), b, &Hc, &rc);
  EXPECT_EQ(Hc.rows(), 20);
  EXPECT_LT((Hc.transpose() * Hc - A).norm(), 1e-10 * A.norm());
  EXPECT_LT((Hc.transpose() * rc - b).norm(), 1e-10 * b.norm());
  EXPECT_LT(Hc.col(17).norm(), 1e-12);
}

TEST(EkfUpdate, CompressionKeepsTheNormalEquationsAlsoWhenRankDeficient) {
  std::mt19937 rng(1);
  MatX H = RandomGaussian(40, 9, rng);
  const VecX r = RandomGaussian(40, 1, rng);
  MatX Hc = H;
  VecX rc = r;
  CompressMeasurement(&Hc, &rc);
  ASSERT_EQ(Hc.rows(), 9);
  EXPECT_LT((Hc.transpose() * Hc - H.transpose() * H).norm(), 1e-10);
  EXPECT_LT((Hc.transpose() * rc - H.transpose() * r).norm(), 1e-10);
  // Unobservable directions make H rank deficient: two columns repeat, one is zero.
  MatX Hd = H;
  Hd.col(3) = Hd.col(1);
  Hd.col(5).setZero();
  MatX Hdc = Hd;
  VecX rdc = r;
  CompressMeasurement(&Hdc, &rdc);
  EXPECT_EQ(Hdc.rows(), 7);
  EXPECT_LT((Hdc.transpose() * Hdc - Hd.transpose() * Hd).norm(), 1e-10);
  EXPECT_LT((Hdc.transpose() * rdc - Hd.transpose() * r).norm(), 1e-10);
  MatX Hs = H.topRows(5);  // not taller than wide: unchanged
  VecX rs = r.head(5);
  CompressMeasurement(&Hs, &rs);
  EXPECT_EQ(Hs.rows(), 5);
}

// A state with `clones` clones of the IMU pose and a random covariance of the IMU block (the
// clones' rows and columns copied from it by AugmentClone).
FilterState StateWithClones(int clones, std::mt19937& rng) {
  FilterState s;
  s.imu_fej = s.imu;
  s.P = 1e-2 * RandomSpd(kImuDim, rng);
  for (int k = 0; k < clones; ++k) s.AugmentClone();
  return s;
}

TEST(EkfUpdate, JosephUpdateMatchesTheStandardKalmanUpdate) {
  std::mt19937 rng(2);
  std::normal_distribution<double> g(0, 1);
  FilterState s = StateWithClones(1, rng);
  const int n = s.dim();
  MatX H(8, n);
  VecX r(8);
  for (int i = 0; i < H.size(); ++i) H.data()[i] = g(rng);
  for (int i = 0; i < r.size(); ++i) r(i) = 0.01 * g(rng);
  const VecX var = VecX::Constant(8, 1e-3);
  const MatX P = s.P;
  const MatX S = H * P * H.transpose() + MatX(var.asDiagonal());
  const MatX K = P * H.transpose() * S.inverse();
  const MatX P_std = P - K * S * K.transpose();
  const VecX dx = K * r;
  const FilterState before = s;
  JosephUpdate(&s, H, r, var);
  EXPECT_LT((s.P - P_std).norm(), 1e-12 * P.norm() + 1e-14);
  EXPECT_LT((s.imu.p_W - before.imu.p_W - dx.segment<3>(kPos)).norm(), 1e-12);
  EXPECT_LT((s.imu.v_W - before.imu.v_W - dx.segment<3>(kVel)).norm(), 1e-12);
  EXPECT_LT((s.clones[0].T_W_B.t() - before.clones[0].T_W_B.t() - dx.segment<3>(kImuDim + 3)).norm(), 1e-12);
  // The first estimates are not touched by an update.
  EXPECT_LT((s.clones[0].T_W_B_fej.t() - before.clones[0].T_W_B_fej.t()).norm(), 1e-15);
}

// Feature rows are zero on the IMU block (JosephUpdate then works on the other columns only);
// an innovation covariance that is not positive definite (LLT fails) takes the LDLT path.
TEST(EkfUpdate, JosephUpdateOnTheNonZeroColumnsAlsoWithAnIndefiniteInnovationMatchesTheKalmanForm) {
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0, 1);
  FilterState s = StateWithClones(2, rng);
  s.P += 1e-3 * RandomSpd(s.dim(), rng);
  const int n = s.dim();
  MatX H = MatX::Zero(6, n);
  for (int i = 0; i < 6; ++i)
    for (int c = kImuDim; c < n; ++c) H(i, c) = g(rng);
  VecX r(6);
  for (int i = 0; i < r.size(); ++i) r(i) = 0.01 * g(rng);
  const MatX P = s.P;
  const Eigen::SelfAdjointEigenSolver<MatX> es(MatX(H * P * H.transpose()));
  const double between = 0.5 * (es.eigenvalues()(2) + es.eigenvalues()(3));
  for (const double v : {1e-3, -between}) {  // positive noise; then S with 3 negative eigenvalues
    FilterState t = s;
    const VecX var = VecX::Constant(6, v);
    const MatX S = H * P * H.transpose() + MatX(var.asDiagonal());
    const MatX K = P * H.transpose() * S.inverse();
    const MatX P_std = P - K * S * K.transpose();
    const VecX dx = JosephUpdate(&t, H, r, var);
    EXPECT_LT((t.P - P_std).norm(), 1e-9 * P_std.norm()) << "noise " << v;
    EXPECT_LT((dx - K * r).norm(), 1e-9 * (K * r).norm()) << "noise " << v;
  }
}

TEST(EkfUpdate, SparseMahalanobisDistanceEqualsTheDenseOne) {
  std::mt19937 rng(4);
  std::normal_distribution<double> g(0, 1);
  const MatX P = RandomSpd(12, rng);
  MatX H = MatX::Zero(3, 12);
  for (int c : {1, 4, 5, 10})
    for (int i = 0; i < 3; ++i) H(i, c) = g(rng);
  const VecX r = VecX::Constant(3, 0.4);
  EXPECT_NEAR(MahalanobisDistanceSparse(H, r, P, 0.3), MahalanobisDistance(H, r, P, 0.3), 1e-10);
}

TEST(EkfUpdate, MahalanobisDistanceOfAConsistentResidualAveragesItsDimension) {
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0, 1);
  const MatX P = RandomSpd(6, rng);
  MatX H(4, 6);
  for (int i = 0; i < H.size(); ++i) H.data()[i] = g(rng);
  const MatX S = H * P * H.transpose() + MatX::Identity(4, 4) * 0.5;
  const Eigen::LLT<MatX> L(S);
  double sum = 0;
  const int runs = 4000;
  for (int k = 0; k < runs; ++k) {
    VecX w(4);
    for (int i = 0; i < 4; ++i) w(i) = g(rng);
    sum += MahalanobisDistance(H, L.matrixL() * w, P, 0.5);
  }
  EXPECT_NEAR(sum / runs, 4.0, 0.2);
  // The Cholesky form gives the same distance.
  const Eigen::LLT<MatX> llt(P);
  VecX r(4);
  r << 0.3, -1.0, 2.0, 0.1;
  EXPECT_NEAR(MahalanobisDistance(H, r, llt.matrixL(), 0.5), MahalanobisDistance(H, r, P, 0.5), 1e-10);
}

}  // namespace
}  // namespace dkvins::filter
