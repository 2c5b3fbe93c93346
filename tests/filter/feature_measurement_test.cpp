// MSCKF feature measurement: the projection Jacobians against central differences, and the
// null-space projection (the point drops out; with first estimates the projected Jacobian still
// annihilates the unobservable directions: yaw and translation of the whole window).
#include "filter/feature_measurement.h"

#include <random>

#include <gtest/gtest.h>

#include "filter_test_math.h"

namespace dkvins::filter {
namespace {

using test_math::PerturbRight;

// Clones on a line looking along +x at a point ahead (the cameras look along their +z).
FilterState WindowLookingAt(int n, std::mt19937& rng) {
  std::normal_distribution<double> g(0, 1);
  FilterState s;
  s.P = MatX::Identity(kImuDim, kImuDim);
  for (int i = 0; i < n; ++i) {
    s.imu.t = i;
    s.imu.R_W_B = so3::Exp(Vec3(0.05 * g(rng), 0.05 * g(rng), 0.05 * g(rng)));
    s.imu.p_W = Vec3(0.2 * g(rng), 0.3 * i, 0.1 * g(rng));
    s.imu_fej = s.imu;
    s.AugmentClone();
  }
  return s;
}

const SE3 kT_B_C(Mat3(so3::Exp(Vec3(0, M_PI / 2, 0))), Vec3(0.02, -0.01, 0.03));  // camera z along body x

TEST(FeatureMeasurement, ProjectionJacobiansMatchNumericDerivatives) {
  const SE3 T_W_B(Mat3(so3::Exp(Vec3(0.1, -0.2, 0.3))), Vec3(0.5, -0.2, 1.0));
  const Vec3 p_W = T_W_B * (kT_B_C * Vec3(0.3, -0.2, 4.0));
  Vec2 z;
  Mat23 Jth, Jp, Jf;
  ASSERT_TRUE(ProjectFeature(T_W_B, kT_B_C, p_W, &z, &Jth, &Jp, &Jf));
  const double h = 1e-6;
  for (int k = 0; k < 3; ++k) {
    const Vec3 e = Vec3::Unit(k) * h;
    Vec2 zp, zm;
    ProjectFeature(PerturbRight(T_W_B, e, Vec3::Zero()), kT_B_C, p_W, &zp);
    ProjectFeature(PerturbRight(T_W_B, -e, Vec3::Zero()), kT_B_C, p_W, &zm);
    EXPECT_LT(((zp - zm) / (2 * h) - Jth.col(k)).norm(), 1e-7) << "dtheta " << k;
    ProjectFeature(PerturbRight(T_W_B, Vec3::Zero(), e), kT_B_C, p_W, &zp);
    ProjectFeature(PerturbRight(T_W_B, Vec3::Zero(), -e), kT_B_C, p_W, &zm);
    EXPECT_LT(((zp - zm) / (2 * h) - Jp.col(k)).norm(), 1e-7) << "dp " << k;
    ProjectFeature(T_W_B, kT_B_C, p_W + e, &zp);
    ProjectFeature(T_W_B, kT_B_C, p_W - e, &zm);
    EXPECT_LT(((zp - zm) / (2 * h) - Jf.col(k)).norm(), 1e-7) << "p_W " << k;
  }
  EXPECT_FALSE(ProjectFeature(T_W_B, kT_B_C, T_W_B * (kT_B_C * Vec3(0, 0, -1)), &z));  // behind the camera
}

// Clone error-state columns of a world yaw (about z) and translation: 6 n x 4.
MatX CloneNullspace(const FilterState& s, bool fej) {
  MatX N = MatX::Zero(s.dim(), 4);
  for (size_t i = 0; i < s.clones.size(); ++i) {
    const SE3& T = fej ? s.clones[i].T_W_B_fej : s.clones[i].T_W_B;
    const int c = s.CloneIndex(static_cast<int>(i));
    N.block<3, 3>(c + 3, 0).setIdentity();
    N.block<3, 1>(c, 3) = T.R().transpose() * Vec3::UnitZ();
    N.block<3, 1>(c + 3, 3) = -Hat(T.t()) * Vec3::UnitZ();
  }
  return N;
}

TEST(FeatureMeasurement, NullSpaceProjectionRemovesThePointAndKeepsTheResidualsOfTheClones) {
  std::mt19937 rng(7);
  FilterState s = WindowLookingAt(5, rng);
  const Vec3 p_W(5.0, 0.6, 0.2);
  std::vector<FeatureObservation> obs;
  for (int i = 0; i < 5; ++i) {
    Vec2 z;
    ASSERT_TRUE(ProjectFeature(s.clones[i].T_W_B, kT_B_C, p_W, &z));
    obs.push_back({i, 0, z + Vec2(1e-3 * i, -2e-3)});
  }
  FeatureLinearization f;
  s.T_B_C = {kT_B_C};
  ASSERT_TRUE(LinearizeFeature(s, obs, p_W, false, &f));
  const MatX H_f = f.H_f;
  const VecX r = f.r;
  ASSERT_EQ(H_f.rows(), 10);
  ProjectOutFeature(&f);
  ASSERT_EQ(f.r.size(), 7);
  ASSERT_EQ(f.H_x.rows(), 7);
  EXPECT_LT(f.H_f.norm(), 1e-12);
  // An isometry onto the complement of range(H_f): |r'|^2 = |r|^2 - |Q1^T r|^2.
  Eigen::HouseholderQR<MatX> qr(H_f);
  const MatX Q1 = qr.householderQ() * MatX::Identity(10, 3);
  EXPECT_NEAR(f.r.squaredNorm(), r.squaredNorm() - (Q1.transpose() * r).squaredNorm(), 1e-14);
  EXPECT_GT(f.r.squaredNorm(), 1e-8);  // the perturbed observations leave a residual
}

TEST(FeatureMeasurement, ProjectedFirstEstimateJacobianAnnihilatesYawAndTranslation) {
  std::mt19937 rng(8);
  FilterState s = WindowLookingAt(6, rng);
  // Updates moved the current estimates away from the first estimates.
  std::normal_distribution<double> g(0, 0.02);
  for (auto& c : s.clones) c.T_W_B = PerturbRight(c.T_W_B, Vec3(g(rng), g(rng), g(rng)), Vec3(g(rng), g(rng), g(rng)));
  const Vec3 p_W(6.0, 0.9, -0.3);
  const SE3 T_B_C1 = kT_B_C * SE3(Quat::Identity(), Vec3(0.11, 0, 0));
  std::vector<FeatureObservation> obs;
  for (int i = 0; i < 6; ++i)
    for (int c = 0; c < 2; ++c) {
      Vec2 z;
      ASSERT_TRUE(ProjectFeature(s.clones[i].T_W_B, c ? T_B_C1 : kT_B_C, p_W, &z));
      obs.push_back({i, c, z});
    }
  s.T_B_C = {kT_B_C, T_B_C1};
  for (bool fej : {false, true}) {
    FeatureLinearization f;
    ASSERT_TRUE(LinearizeFeature(s, obs, p_W, fej, &f));
    ProjectOutFeature(&f);
    EXPECT_LT((f.H_x * CloneNullspace(s, fej)).norm(), 1e-9) << (fej ? "first estimates" : "current estimates");
  }
}

// Rolling shutter: each observation sees its clone's pose moved over its row time at the clone's
// rates (Clone::PoseAfter). Observations made from those poses leave no residual, and the clone
// columns of H_x match central differences of the residual (r = z - h: dr/dx = -H_x).
TEST(FeatureMeasurement, RollingShutterRowTimesMoveTheClonePoseAndItsJacobianMatchesNumeric) {
  std::mt19937 rng(9);
  FilterState s = WindowLookingAt(4, rng);
  for (auto& c : s.clones) {
    c.w_B = Vec3(0.8, -2.5, 1.2);  // rad/s
    c.v_W = Vec3(0.4, 1.5, -0.3);  // m/s
  }
  s.T_B_C = {kT_B_C};
  const Vec3 p_W(5.0, 0.6, 0.2);
  std::vector<FeatureObservation> obs;
  for (int i = 0; i < 4; ++i) {
    const double dt_row = (i - 1.5) * 4e-3;  // s, +-6 ms: rows above and below the centre
    Vec2 z;
    ASSERT_TRUE(ProjectFeature(s.clones[i].PoseAfter(s.clones[i].T_W_B, dt_row), kT_B_C, p_W, &z));
    obs.push_back({i, 0, z, dt_row});
  }
  FeatureLinearization f;
  ASSERT_TRUE(LinearizeFeature(s, obs, p_W, false, &f));
  EXPECT_LT(f.r.norm(), 1e-12);
  // Without the row times the same observations do leave a residual.
  std::vector<FeatureObservation> global = obs;
  for (auto& o : global) o.dt_row = 0.0;
  FeatureLinearization fg;
  ASSERT_TRUE(LinearizeFeature(s, global, p_W, false, &fg));
  EXPECT_GT(fg.r.norm(), 1e-3);
  const double h = 1e-6;
  for (int i = 0; i < 4; ++i)
    for (int k = 0; k < 6; ++k) {
      const Vec3 e = Vec3::Unit(k % 3) * h;
      FilterState sp = s, sm = s;
      sp.clones[i].T_W_B = k < 3 ? PerturbRight(s.clones[i].T_W_B, e, Vec3::Zero()) : PerturbRight(s.clones[i].T_W_B, Vec3::Zero(), e);
      sm.clones[i].T_W_B = k < 3 ? PerturbRight(s.clones[i].T_W_B, -e, Vec3::Zero()) : PerturbRight(s.clones[i].T_W_B, Vec3::Zero(), -e);
      FeatureLinearization fp, fm;
      ASSERT_TRUE(LinearizeFeature(sp, obs, p_W, false, &fp));
      ASSERT_TRUE(LinearizeFeature(sm, obs, p_W, false, &fm));
      const VecX numeric = -(fp.r - fm.r) / (2 * h);
      EXPECT_LT((numeric - f.H_x.col(s.CloneIndex(i) + k)).norm(), 1e-7) << "clone " << i << " column " << k;
    }
}

}  // namespace
}  // namespace dkvins::filter
