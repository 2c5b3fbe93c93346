#include "core/pose_manifold.h"

#include <random>

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include "backend/parameter_blocks.h"
#include "core/lie.h"
#include "support/numeric_diff.h"

namespace dkvins::backend {
namespace {

using Vec7 = Eigen::Matrix<double, 7, 1>;

Vec7 Block(const SE3& T) {
  Vec7 b;
  PoseToBlock(T, b.data());
  return b;
}

std::vector<SE3> TestPoses() {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<SE3> out = {SE3::Identity()};
  for (int i = 0; i < 10; ++i)
    out.push_back(SE3::Exp((Vec6() << n(rng), n(rng), n(rng), n(rng), n(rng), n(rng)).finished()));
  return out;
}

TEST(PoseManifold, PlusMatchesSE3PlusAndKeepsUnitQuaternion) {
  const PoseManifold m;
  const Vec6 d = (Vec6() << 0.1, -0.2, 0.3, 0.4, -0.1, 0.2).finished();
  for (const SE3& T : TestPoses()) {
    const Vec7 x = Block(T);
    Vec7 y;
    ASSERT_TRUE(m.Plus(x.data(), d.data(), y.data()));
    const SE3 ref = T.Plus(d);
    EXPECT_LT((PoseFromBlock(y.data()).Matrix() - ref.Matrix()).norm(), 1e-12);
    EXPECT_NEAR(y.tail<4>().norm(), 1.0, 1e-12);
    // Rotation is perturbed on the right: R Exp(d_phi); translation additive.
    EXPECT_LT((ref.R() - T.R() * so3::Exp(d.tail<3>())).norm(), 1e-12);
    EXPECT_LT((ref.t() - (T.t() + d.head<3>())).norm(), 1e-12);
    Vec7 z;
    const Vec6 zero = Vec6::Zero();
    m.Plus(x.data(), zero.data(), z.data());
    EXPECT_LT((PoseFromBlock(z.data()).Matrix() - T.Matrix()).norm(), 1e-12);
  }
}

TEST(PoseManifold, MinusInvertsPlus) {
  const PoseManifold m;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (const SE3& T : TestPoses()) {
    for (int k = 0; k < 5; ++k) {
      Vec6 d;
      for (int e = 0; e < 6; ++e) d(e) = u(rng);
      const Vec7 x = Block(T);
      Vec7 y;
      m.Plus(x.data(), d.data(), y.data());
      Vec6 back;
      ASSERT_TRUE(m.Minus(y.data(), x.data(), back.data()));
      EXPECT_LT((back - d).norm(), 1e-10) << d.transpose();
      // And y [-] x [+] x == y for arbitrary pairs.
      const Vec7 w = Block(TestPoses()[(k + 3) % 10]);
      Vec6 dw;
      m.Minus(w.data(), x.data(), dw.data());
      Vec7 w2;
      m.Plus(x.data(), dw.data(), w2.data());
      EXPECT_LT((PoseFromBlock(w2.data()).Matrix() - PoseFromBlock(w.data()).Matrix()).norm(), 1e-10);
    }
  }
}

TEST(PoseManifold, JacobiansFollowTheTangentConvention) {
  const PoseManifold m;
  const Vec7 x = Block(TestPoses()[4]);
  Eigen::Matrix<double, 7, 6, Eigen::RowMajor> Jp;
  Eigen::Matrix<double, 6, 7, Eigen::RowMajor> Jm;
  ASSERT_TRUE(m.PlusJacobian(x.data(), Jp.data()));
  ASSERT_TRUE(m.MinusJacobian(x.data(), Jm.data()));
  EXPECT_TRUE(Jp.topRows<6>().isIdentity());
  EXPECT_TRUE(Jp.row(6).isZero());
  EXPECT_TRUE((Jm * Jp).isIdentity());
  EXPECT_EQ(m.AmbientSize(), 7);
  EXPECT_EQ(m.TangentSize(), 6);
}

// r = T_W_B * p_B - p_W, with d r / d(tangent) in the first 6 columns (parameter_blocks.h):
// d r / d t = I, d r / d phi = -R [p_B]x.
class PointAlignmentFactor : public ceres::SizedCostFunction<3, 7> {
 public:
  PointAlignmentFactor(const Vec3& p_B, const Vec3& p_W) : p_B_(p_B), p_W_(p_W) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const SE3 T = PoseFromBlock(parameters[0]);
    Eigen::Map<Vec3> r(residuals);
    r = T * p_B_ - p_W_;
    if (jacobians && jacobians[0]) {
      Eigen::Map<Eigen::Matrix<double, 3, 7, Eigen::RowMajor>> J(jacobians[0]);
      J.setZero();
      J.leftCols<3>().setIdentity();
      J.block<3, 3>(0, 3) = -T.R() * Hat(p_B_);
    }
    return true;
  }

 private:
  Vec3 p_B_, p_W_;
};

TEST(PoseManifold, CeresFitsAPoseWithTheManifold) {
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  const SE3 truth = SE3::Exp((Vec6() << 1.0, -2.0, 0.5, 0.7, -1.2, 2.0).finished());
  std::vector<Vec3> pts;
  for (int i = 0; i < 20; ++i) pts.push_back(Vec3(n(rng), n(rng), n(rng)) * 2.0);

  // The analytic Jacobian agrees with differentiation through Plus.
  const Vec7 x0 = Block(SE3::Exp((Vec6() << 0.2, 0.1, -0.3, 0.4, 0.5, -0.6).finished()));
  const PointAlignmentFactor probe(pts[0], truth * pts[0]);
  const PoseManifold m;
  auto f = [&](const Eigen::VectorXd& d) -> Eigen::VectorXd {
    Vec7 x;
    m.Plus(x0.data(), d.data(), x.data());
    const double* params[1] = {x.data()};
    Vec3 r;
    probe.Evaluate(params, r.data(), nullptr);
    return r;
  };
  Eigen::Matrix<double, 3, 7, Eigen::RowMajor> Ja;
  double* jac[1] = {Ja.data()};
  const double* params[1] = {x0.data()};
  Vec3 r;
  probe.Evaluate(params, r.data(), jac);
  EXPECT_LT((Ja.leftCols<6>() - test::NumericJacobian(f, 6)).norm(), 1e-8);

  // Start far away (rotation error > 90 degrees) and converge.
  Vec7 x = Block(SE3::Identity());
  ceres::Problem problem;
  for (const Vec3& p : pts) problem.AddResidualBlock(new PointAlignmentFactor(p, truth * p), nullptr, x.data());
  problem.SetManifold(x.data(), new PoseManifold);
  ceres::Solver::Options opt;
  opt.linear_solver_type = ceres::DENSE_QR;
  opt.num_threads = 1;
  opt.max_num_iterations = 100;
  opt.function_tolerance = 1e-16;
  opt.parameter_tolerance = 1e-16;
  ceres::Solver::Summary summary;
  ceres::Solve(opt, &problem, &summary);
  EXPECT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
  const SE3 est = PoseFromBlock(x.data());
  EXPECT_LT((est.t() - truth.t()).norm(), 1e-8) << summary.BriefReport();
  EXPECT_LT(so3::Log(Quat(est.so3().conjugate() * truth.so3())).norm(), 1e-8) << summary.BriefReport();
  EXPECT_NEAR(x.tail<4>().norm(), 1.0, 1e-12);
  EXPECT_LT(summary.iterations.size(), 50u);
}

}  // namespace
}  // namespace dkvins::backend
