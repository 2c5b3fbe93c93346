// SLAM features (anchored inverse depth): the world point's and the anchor change's Jacobians
// against central differences, a feature observation's whole Jacobian over every error-state
// column (clones, anchor, the feature, extrinsics, rolling shutter), the anchor change keeping the
// point and its covariance, and the state's bookkeeping when features join and leave.
#include "filter/slam_feature.h"

#include <random>

#include <gtest/gtest.h>

#include "filter_test_math.h"

namespace dkvins::filter {
namespace {

using test_math::kT_B_C0;
using test_math::kT_B_C1;
using test_math::PerturbRight;
using test_math::RandomSpd;

const SE3 kT_W_Ba(Mat3(so3::Exp(Vec3(0.1, -0.2, 0.3))), Vec3(0.5, -0.2, 1.0));
const SE3 kT_W_Bb(Mat3(so3::Exp(Vec3(0.05, -0.1, 0.45))), Vec3(0.7, 0.1, 1.1));
const Vec3 kAbr(0.1, -0.05, 0.25);  // 4 m ahead of camera 0

TEST(SlamFeature, WorldPointJacobiansMatchNumericDerivatives) {
  SlamPointJacobians J;
  const Vec3 p = SlamFeatureWorld(kT_W_Ba, kT_B_C0, kAbr, &J);
  EXPECT_LT((p - kT_W_Ba * (kT_B_C0 * Vec3(0.4, -0.2, 4.0))).norm(), 1e-12);
  const double h = 1e-6;
  for (int k = 0; k < 3; ++k) {
    const Vec3 e = Vec3::Unit(k) * h, z = Vec3::Zero();
    auto diff = [&](const Vec3& a, const Vec3& b) { return Vec3((a - b) / (2 * h)); };
    EXPECT_LT((diff(SlamFeatureWorld(PerturbRight(kT_W_Ba, e, z), kT_B_C0, kAbr),
                    SlamFeatureWorld(PerturbRight(kT_W_Ba, -e, z), kT_B_C0, kAbr)) - J.anchor_theta.col(k)).norm(), 1e-6);
    EXPECT_LT((diff(SlamFeatureWorld(PerturbRight(kT_W_Ba, z, e), kT_B_C0, kAbr),
                    SlamFeatureWorld(PerturbRight(kT_W_Ba, z, -e), kT_B_C0, kAbr)) - J.anchor_p.col(k)).norm(), 1e-6);
    EXPECT_LT((diff(SlamFeatureWorld(kT_W_Ba, kT_B_C0, kAbr + e), SlamFeatureWorld(kT_W_Ba, kT_B_C0, kAbr - e)) -
               J.abr.col(k)).norm(), 1e-5);
    EXPECT_LT((diff(SlamFeatureWorld(kT_W_Ba, PerturbRight(kT_B_C0, e, z), kAbr),
                    SlamFeatureWorld(kT_W_Ba, PerturbRight(kT_B_C0, -e, z), kAbr)) - J.ext_theta.col(k)).norm(), 1e-6);
    EXPECT_LT((diff(SlamFeatureWorld(kT_W_Ba, PerturbRight(kT_B_C0, z, e), kAbr),
                    SlamFeatureWorld(kT_W_Ba, PerturbRight(kT_B_C0, z, -e), kAbr)) - J.ext_p.col(k)).norm(), 1e-6);
  }
}

TEST(SlamFeature, AnchorChangeJacobiansMatchNumericDerivativesAndKeepThePoint) {
  const AnchorChange c = ChangeAnchorJacobians(kT_W_Ba, kT_W_Bb, kT_B_C0, kAbr);
  ASSERT_TRUE(c.ok);
  EXPECT_LT((SlamFeatureWorld(kT_W_Bb, kT_B_C0, c.abr) - SlamFeatureWorld(kT_W_Ba, kT_B_C0, kAbr)).norm(), 1e-12);
  const double h = 1e-6;
  auto abr = [](const SE3& a, const SE3& b, const SE3& e, const Vec3& f) { return ChangeAnchorJacobians(a, b, e, f).abr; };
  for (int k = 0; k < 6; ++k) {
    const Vec3 th = k < 3 ? Vec3(Vec3::Unit(k) * h) : Vec3::Zero(), dp = k < 3 ? Vec3::Zero() : Vec3(Vec3::Unit(k - 3) * h);
    const Vec3 Ja = (abr(PerturbRight(kT_W_Ba, th, dp), kT_W_Bb, kT_B_C0, kAbr) -
                     abr(PerturbRight(kT_W_Ba, -th, -dp), kT_W_Bb, kT_B_C0, kAbr)) / (2 * h);
    const Vec3 Jb = (abr(kT_W_Ba, PerturbRight(kT_W_Bb, th, dp), kT_B_C0, kAbr) -
                     abr(kT_W_Ba, PerturbRight(kT_W_Bb, -th, -dp), kT_B_C0, kAbr)) / (2 * h);
    const Vec3 Je = (abr(kT_W_Ba, kT_W_Bb, PerturbRight(kT_B_C0, th, dp), kAbr) -
                     abr(kT_W_Ba, kT_W_Bb, PerturbRight(kT_B_C0, -th, -dp), kAbr)) / (2 * h);
    EXPECT_LT((Ja - c.J_a.col(k)).norm(), 1e-6) << "anchor a column " << k;
    EXPECT_LT((Jb - c.J_b.col(k)).norm(), 1e-6) << "anchor b column " << k;
    EXPECT_LT((Je - c.J_ext.col(k)).norm(), 1e-6) << "extrinsics column " << k;
    if (k < 3) {
      const Vec3 e = Vec3::Unit(k) * h;
      const Vec3 Jf = (abr(kT_W_Ba, kT_W_Bb, kT_B_C0, kAbr + e) - abr(kT_W_Ba, kT_W_Bb, kT_B_C0, kAbr - e)) / (2 * h);
      EXPECT_LT((Jf - c.J_abr.col(k)).norm(), 1e-6) << "abr column " << k;
    }
  }
  // Behind the new anchor's camera: refused.
  const SE3 behind = kT_W_Ba * SE3(Quat(Eigen::AngleAxisd(M_PI, Vec3::UnitZ())), Vec3::Zero());
  EXPECT_FALSE(ChangeAnchorJacobians(kT_W_Ba, behind, kT_B_C0, kAbr).ok);
}

// Three clones, both extrinsics in the state, one SLAM feature anchored in clone 0.
FilterState StateWithFeature(std::mt19937& rng) {
  FilterState s;
  s.T_B_C = {kT_B_C0, kT_B_C1};
  s.extrinsics_in_state = 2;
  s.P = MatX::Identity(kImuDim + 12, kImuDim + 12);
  const SE3 poses[3] = {kT_W_Ba, kT_W_Bb, SE3(Mat3(so3::Exp(Vec3(0.0, -0.05, 0.5))), Vec3(0.9, 0.3, 1.0))};
  for (const SE3& T : poses) {
    s.imu.R_W_B = T.R();
    s.imu.p_W = T.t();
    s.imu_fej = s.imu;
    s.AugmentClone();
    s.clones.back().w_B = Vec3(0.3, -0.2, 0.5);
    s.clones.back().v_W = Vec3(0.5, 0.1, -0.2);
  }
  SlamFeature f;
  f.id = 7;
  f.anchor = 0;
  f.abr = f.abr_fej = kAbr;
  s.AddSlamFeatures({f}, MatX::Zero(3, s.dim()), Mat3::Identity());
  s.P = RandomSpd(s.dim(), rng);
  return s;
}

// The predicted measurements of obs at state s (first_estimates off).
VecX Predict(const FilterState& s, const std::vector<FeatureObservation>& obs) {
  FeatureLinearization lin;
  EXPECT_TRUE(LinearizeSlamFeature(s, s.slam[0], obs, false, &lin));
  VecX z(lin.r.size());
  for (size_t k = 0; k < obs.size(); ++k) z.segment<2>(2 * k) = obs[k].xy - lin.r.segment<2>(2 * k);
  return z;
}

TEST(SlamFeature, ObservationJacobianMatchesNumericDerivativesOverTheWholeErrorState) {
  std::mt19937 rng(3);
  const FilterState s = StateWithFeature(rng);
  // Seen by the anchor itself, by the other clones, left and right, one row late (rolling shutter).
  const std::vector<FeatureObservation> obs{{0, 0, Vec2(0.1, -0.05), 0.0}, {0, 1, Vec2(0.08, -0.05), 0.0},
                                            {1, 0, Vec2(0.05, 0.02), 0.004}, {2, 1, Vec2(0.0, 0.03), 0.01}};
  FeatureLinearization lin;
  ASSERT_TRUE(LinearizeSlamFeature(s, s.slam[0], obs, false, &lin));
  MatX H = lin.H_x;
  EXPECT_TRUE(H.middleCols<3>(s.SlamIndex(0)).isZero(0.0));  // H_f is separate
  H.middleCols<3>(s.SlamIndex(0)) = lin.H_f;
  const double h = 1e-6;
  for (int k = 0; k < s.dim(); ++k) {
    FilterState sp = s, sm = s;
    sp.ApplyCorrection(VecX::Unit(s.dim(), k) * h);
    sm.ApplyCorrection(VecX::Unit(s.dim(), k) * -h);
    const VecX num = (Predict(sp, obs) - Predict(sm, obs)) / (2 * h);
    EXPECT_LT((num - H.col(k)).norm(), 1e-5 * std::max(1.0, num.norm())) << "error-state column " << k;
  }
}

TEST(SlamFeature, FirstEstimateJacobiansUseTheFirstEstimatesAndTheCurrentResidual) {
  std::mt19937 rng(4);
  FilterState s = StateWithFeature(rng);
  const std::vector<FeatureObservation> obs{{1, 0, Vec2(0.05, 0.02), 0.0}};
  FeatureLinearization at_fej, now, fej;
  ASSERT_TRUE(LinearizeSlamFeature(s, s.slam[0], obs, false, &at_fej));
  // Move the clones and the feature away from their first estimates (the extrinsics have none):
  // FEJ keeps the Jacobians, not the residual.
  VecX dx = VecX::Constant(s.dim(), 0.01);
  dx.segment(s.ExtrinsicIndex(0), 12).setZero();
  s.ApplyCorrection(dx);
  ASSERT_TRUE(LinearizeSlamFeature(s, s.slam[0], obs, false, &now));
  ASSERT_TRUE(LinearizeSlamFeature(s, s.slam[0], obs, true, &fej));
  EXPECT_LT((fej.H_x - at_fej.H_x).norm(), 1e-12);
  EXPECT_LT((fej.H_f - at_fej.H_f).norm(), 1e-12);
  EXPECT_GT((now.H_x - at_fej.H_x).norm(), 1e-4);
  EXPECT_LT((fej.r - now.r).norm(), 1e-15);
}

// The world point's covariance (from the state's) is the same before and after the anchor moves.
Mat3 WorldPointCovariance(const FilterState& s) {
  const SlamFeature& f = s.slam[0];
  SlamPointJacobians Jw;
  SlamFeatureWorld(s.clones[static_cast<size_t>(f.anchor)].T_W_B, s.T_B_C[0], f.abr, &Jw);
  MatX J = MatX::Zero(3, s.dim());
  J.middleCols<3>(s.SlamIndex(0)) = Jw.abr;
  J.middleCols<3>(s.CloneIndex(f.anchor)) = Jw.anchor_theta;
  J.middleCols<3>(s.CloneIndex(f.anchor) + 3) = Jw.anchor_p;
  J.middleCols<3>(s.ExtrinsicIndex(0)) = Jw.ext_theta;
  J.middleCols<3>(s.ExtrinsicIndex(0) + 3) = Jw.ext_p;
  return J * s.P * J.transpose();
}

TEST(SlamFeature, ChangeAnchorKeepsTheWorldPointAndItsCovariance) {
  std::mt19937 rng(5);
  FilterState s = StateWithFeature(rng);
  s.clones[2].T_W_B_fej = PerturbRight(s.clones[2].T_W_B, Vec3(0.01, 0, 0), Vec3(0, 0.02, 0));
  const Vec3 p0 = SlamFeatureWorld(s.clones[0].T_W_B, kT_B_C0, s.slam[0].abr);
  const Vec3 p0_fej = SlamFeatureWorld(s.clones[0].T_W_B_fej, kT_B_C0, s.slam[0].abr_fej);
  const Mat3 C0 = WorldPointCovariance(s);
  const MatX P0 = s.P;
  ASSERT_TRUE(ChangeAnchor(&s, 0, 2, false));
  EXPECT_EQ(s.slam[0].anchor, 2);
  EXPECT_LT((SlamFeatureWorld(s.clones[2].T_W_B, kT_B_C0, s.slam[0].abr) - p0).norm(), 1e-12);
  EXPECT_LT((SlamFeatureWorld(s.clones[2].T_W_B_fej, kT_B_C0, s.slam[0].abr_fej) - p0_fej).norm(), 1e-12);
  EXPECT_LT((WorldPointCovariance(s) - C0).norm(), 1e-9 * C0.norm());
  const int fi = s.SlamIndex(0), n = s.dim();
  EXPECT_LT((s.P - s.P.transpose()).norm(), 1e-12);
  EXPECT_EQ(s.P.topLeftCorner(fi, fi), P0.topLeftCorner(fi, fi));  // the rest is untouched
  EXPECT_EQ(s.P.bottomRightCorner(n - fi - 3, n - fi - 3), P0.bottomRightCorner(n - fi - 3, n - fi - 3));
  // Marginalizing the old anchor now works and shifts the anchor index.
  s.MarginalizeClone(0);
  EXPECT_EQ(s.slam[0].anchor, 1);
  EXPECT_THROW(s.MarginalizeClone(1), std::logic_error);
}

TEST(SlamFeature, ChangeAnchorLeavesAHeldExtrinsicTranslationUncorrelated) {
  std::mt19937 rng(7);
  FilterState s = StateWithFeature(rng);
  const int e = s.ExtrinsicIndex(0) + 3, fi = s.SlamIndex(0);
  s.P.middleRows(e, 3).setZero();  // held: uncorrelated with everything
  s.P.middleCols(e, 3).setZero();
  s.P.block<3, 3>(e, e) = 1e-4 * Mat3::Identity();
  FilterState free_translation = s;
  ASSERT_TRUE(ChangeAnchor(&s, 0, 2, false, true));
  EXPECT_TRUE(s.P.block(fi, e, 3, 3).isZero(0.0));
  ASSERT_TRUE(ChangeAnchor(&free_translation, 0, 2, false, false));
  EXPECT_GT(free_translation.P.block(fi, e, 3, 3).norm(), 1e-8);  // the point depends on it
}

TEST(FilterState, SlamFeaturesSitBeforeTheClonesAndLeaveWithoutTouchingTheRest) {
  std::mt19937 rng(6);
  FilterState s;
  s.P = RandomSpd(kImuDim, rng);
  for (int i = 0; i < 2; ++i) {
    s.imu.p_W = Vec3(i, 0, 0);
    s.imu_fej = s.imu;
    s.AugmentClone();
  }
  s.P = RandomSpd(s.dim(), rng);
  const MatX P0 = s.P;
  const int n = s.dim();
  MatX P_fx = MatX::Random(6, n);
  const MatX P_ff = RandomSpd(6, rng);
  SlamFeature a, b;
  a.id = 1;
  b.id = 2;
  s.AddSlamFeatures({a, b}, P_fx, P_ff);
  ASSERT_EQ(s.dim(), n + 6);
  EXPECT_EQ(s.SlamIndex(1), kImuDim + 3);
  EXPECT_EQ(s.CloneIndex(0), kImuDim + 6);
  EXPECT_EQ(s.P.block(kImuDim, kImuDim, 6, 6), 0.5 * (P_ff + P_ff.transpose()));
  EXPECT_EQ(s.P.block(kImuDim, 0, 6, kImuDim), P_fx.leftCols(kImuDim));
  EXPECT_EQ(s.P.block(kImuDim, kImuDim + 6, 6, 12), P_fx.rightCols(12));
  EXPECT_EQ(s.P.block(s.CloneIndex(0), s.CloneIndex(0), 12, 12), P0.bottomRightCorner(12, 12));
  VecX dx = VecX::Zero(s.dim());
  dx.segment<3>(s.SlamIndex(1)) = Vec3(0.1, 0.2, 0.3);
  s.ApplyCorrection(dx);
  EXPECT_EQ(s.slam[1].abr, Vec3(0.1, 0.2, 1.3));
  s.RemoveSlamFeature(0);
  s.RemoveSlamFeature(0);
  EXPECT_EQ(s.P, P0);
}

}  // namespace
}  // namespace dkvins::filter
