#include "core/lie.h"

#include <random>

#include <gtest/gtest.h>

#include "support/numeric_diff.h"

namespace dkvins {
namespace {

using test::NumericJacobian;

std::vector<Vec3> TestRotationVectors() {
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<Vec3> out = {Vec3::Zero(), Vec3(1e-9, -2e-9, 1e-9), Vec3(1e-6, 0, 0), Vec3(0.3, -0.2, 0.1),
                           Vec3(0, 0, 3.1), Vec3(2.0, 1.0, -0.5)};
  for (int i = 0; i < 20; ++i) out.push_back(Vec3(n(rng), n(rng), n(rng)).normalized() * (0.01 + 3.0 * i / 20));
  return out;
}

TEST(SO3, HatVeeRoundTrip) {
  const Vec3 v(0.1, -2.0, 3.0);
  EXPECT_TRUE(Vee(Hat(v)).isApprox(v));
  EXPECT_TRUE((Hat(v) * Vec3(1, 2, 3)).isApprox(v.cross(Vec3(1, 2, 3))));
}

TEST(SO3, ExpLogRoundTrip) {
  for (const Vec3& phi : TestRotationVectors()) {
    const Mat3 R = so3::Exp(phi);
    EXPECT_NEAR((R.transpose() * R - Mat3::Identity()).norm(), 0, 1e-12);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
    EXPECT_LT((so3::Log(R) - phi).norm(), 1e-9) << phi.transpose();
    EXPECT_LT((so3::Exp(so3::Log(R)) - R).norm(), 1e-12);
  }
}

TEST(SO3, ExpMatchesAngleAxis) {
  const Vec3 phi(0.4, -1.1, 0.7);
  const Mat3 ref = Eigen::AngleAxisd(phi.norm(), phi.normalized()).toRotationMatrix();
  EXPECT_LT((so3::Exp(phi) - ref).norm(), 1e-14);
}

TEST(SO3, LogNearPiStaysBounded) {
  const Vec3 axis = Vec3(1, 2, -1).normalized();
  const Vec3 phi = axis * (M_PI - 1e-7);
  EXPECT_LT((so3::Exp(so3::Log(so3::Exp(phi))) - so3::Exp(phi)).norm(), 1e-10);
  EXPECT_LE(so3::Log(so3::Exp(phi)).norm(), M_PI + 1e-12);
}

// Exp(phi + d) = Exp(phi) Exp(Jr d): check Jr numerically as d Log(Exp(phi)^-1 Exp(phi + d)) / d d.
TEST(SO3, RightJacobianMatchesNumeric) {
  for (const Vec3& phi : TestRotationVectors()) {
    if (phi.norm() > 3.0) continue;  // Log is not smooth at pi
    const Mat3 R = so3::Exp(phi);
    auto f = [&](const Eigen::VectorXd& d) -> Eigen::VectorXd {
      return so3::Log(Mat3(R.transpose() * so3::Exp(phi + d)));
    };
    const Eigen::MatrixXd Jn = NumericJacobian(f, 3);
    EXPECT_LT((Jn - so3::RightJacobian(phi)).norm(), 1e-7) << phi.transpose();
  }
}

TEST(SO3, LeftJacobianMatchesNumeric) {
  for (const Vec3& phi : TestRotationVectors()) {
    if (phi.norm() > 3.0) continue;
    const Mat3 R = so3::Exp(phi);
    auto f = [&](const Eigen::VectorXd& d) -> Eigen::VectorXd {
      return so3::Log(Mat3(so3::Exp(phi + d) * R.transpose()));
    };
    EXPECT_LT((NumericJacobian(f, 3) - so3::LeftJacobian(phi)).norm(), 1e-7);
  }
}

// d Log(R Exp(d)) / d d = Jr^-1(Log R).
TEST(SO3, RightJacobianInverseIsDerivativeOfLog) {
  for (const Vec3& phi : TestRotationVectors()) {
    if (phi.norm() > 3.0) continue;
    const Mat3 R = so3::Exp(phi);
    auto f = [&](const Eigen::VectorXd& d) -> Eigen::VectorXd { return so3::Log(Mat3(R * so3::Exp(d))); };
    EXPECT_LT((NumericJacobian(f, 3) - so3::RightJacobianInverse(phi)).norm(), 1e-7);
    EXPECT_LT((so3::RightJacobian(phi) * so3::RightJacobianInverse(phi) - Mat3::Identity()).norm(), 1e-10);
    EXPECT_LT((so3::LeftJacobian(phi) * so3::LeftJacobianInverse(phi) - Mat3::Identity()).norm(), 1e-10);
  }
}

TEST(SO3, AdjointIdentity) {
  // R Exp(v) R^T = Exp(R v)
  const Mat3 R = so3::Exp(Vec3(0.3, 0.5, -0.2));
  const Vec3 v(0.1, 0.2, 0.3);
  EXPECT_LT((R * so3::Exp(v) * R.transpose() - so3::Exp(R * v)).norm(), 1e-12);
}

TEST(SO3, OrthonormalizeProjectsNoisyMatrix) {
  Mat3 R = so3::Exp(Vec3(0.2, -0.3, 0.9));
  Mat3 noisy = R;
  noisy(0, 1) += 1e-4;
  const Mat3 P = so3::Orthonormalize(noisy);
  EXPECT_NEAR((P.transpose() * P - Mat3::Identity()).norm(), 0, 1e-12);
  EXPECT_LT((P - R).norm(), 2e-4);
}

TEST(SE3, ExpLogRoundTrip) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < 30; ++i) {
    Vec6 xi;
    for (int k = 0; k < 6; ++k) xi(k) = n(rng);
    if (xi.tail<3>().norm() > 3.0) xi.tail<3>() *= 2.5 / xi.tail<3>().norm();
    const SE3 T = SE3::Exp(xi);
    EXPECT_LT((T.Log() - xi).norm(), 1e-9);
  }
  EXPECT_LT(SE3::Exp(Vec6::Zero()).Log().norm(), 1e-15);
}

TEST(SE3, ExpMatchesMatrixExponentialSeries) {
  Vec6 xi;
  xi << 0.5, -0.2, 1.0, 0.3, 0.2, -0.4;
  Mat4 X = Mat4::Zero();
  X.topLeftCorner<3, 3>() = Hat(xi.tail<3>());
  X.topRightCorner<3, 1>() = xi.head<3>();
  Mat4 E = Mat4::Identity(), term = Mat4::Identity();
  for (int k = 1; k < 30; ++k) {
    term = term * X / k;
    E += term;
  }
  EXPECT_LT((SE3::Exp(xi).Matrix() - E).norm(), 1e-12);
}

TEST(SE3, GroupAxioms) {
  const SE3 A(so3::ExpQuat(Vec3(0.1, 0.2, 0.3)), Vec3(1, 2, 3));
  const SE3 B(so3::ExpQuat(Vec3(-0.5, 0.1, 0.9)), Vec3(-1, 0.5, 2));
  const SE3 C(so3::ExpQuat(Vec3(0.7, -0.1, 0.2)), Vec3(0, 0, 1));
  EXPECT_LT(((A * B) * C).Matrix().isApprox((A * (B * C)).Matrix()) ? 0 : 1, 1);
  EXPECT_LT(((A * A.Inverse()).Matrix() - Mat4::Identity()).norm(), 1e-12);
  EXPECT_LT(((A * B).Matrix() - A.Matrix() * B.Matrix()).norm(), 1e-12);
  const Vec3 p(0.3, -0.7, 2.0);
  EXPECT_LT((A * p - (A.Matrix() * p.homogeneous()).head<3>()).norm(), 1e-12);
}

TEST(SE3, PlusMinusConsistent) {
  const SE3 T(so3::ExpQuat(Vec3(0.4, -0.3, 1.2)), Vec3(3, -1, 0.5));
  Vec6 d;
  d << 0.01, -0.2, 0.3, 0.05, -0.1, 0.2;
  EXPECT_LT((T.Plus(d).Minus(T) - d).norm(), 1e-12);
  EXPECT_LT(T.Minus(T).norm(), 1e-15);
  const SE3 U(so3::ExpQuat(Vec3(0.1, 0.1, 0.1)), Vec3(0, 0, 1));
  EXPECT_LT((T.Plus(U.Minus(T)).Matrix() - U.Matrix()).norm(), 1e-12);
}

TEST(SE3, AdjointMatchesConjugation) {
  const SE3 T(so3::ExpQuat(Vec3(0.4, -0.3, 1.2)), Vec3(3, -1, 0.5));
  Vec6 xi;
  xi << 0.1, 0.2, -0.3, 0.05, 0.02, -0.04;
  const SE3 lhs = SE3::Exp(Adjoint(T) * xi);
  const SE3 rhs = T * SE3::Exp(xi) * T.Inverse();
  EXPECT_LT((lhs.Matrix() - rhs.Matrix()).norm(), 1e-12);
}

}  // namespace
}  // namespace dkvins
