#include "core/lie.h"

#include <Eigen/SVD>
#include <cmath>

namespace dkvins {

Mat3 Hat(const Vec3& v) {
  Mat3 m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

Vec3 Vee(const Mat3& m) { return Vec3(m(2, 1), m(0, 2), m(1, 0)); }

namespace so3 {
namespace {
constexpr double kSmall = 1e-5;

// Coefficients of Jr = I - a [phi]x + b [phi]x^2.
void JacobianCoeffs(double theta, double* a, double* b) {
  const double t2 = theta * theta;
  if (theta < kSmall) {
    *a = 0.5 - t2 / 24.0;
    *b = 1.0 / 6.0 - t2 / 120.0;
  } else {
    *a = (1.0 - std::cos(theta)) / t2;
    *b = (theta - std::sin(theta)) / (t2 * theta);
  }
}

// Coefficient c of Jr^-1 = I + 1/2 [phi]x + c [phi]x^2.
double InverseCoeff(double theta) {
  if (theta < kSmall) return 1.0 / 12.0 + theta * theta / 720.0;
  return 1.0 / (theta * theta) - (1.0 + std::cos(theta)) / (2.0 * theta * std::sin(theta));
}
}  // namespace

Quat ExpQuat(const Vec3& phi) {
  const double theta = phi.norm();
  const double half = 0.5 * theta;
  // sin(theta/2)/theta, with its Taylor series near zero.
  const double k = theta < kSmall ? 0.5 - theta * theta / 48.0 : std::sin(half) / theta;
  Quat q(std::cos(half), k * phi.x(), k * phi.y(), k * phi.z());
  return q.normalized();
}

Mat3 Exp(const Vec3& phi) { return ExpQuat(phi).toRotationMatrix(); }

Vec3 Log(const Quat& q_in) {
  Quat q = q_in.normalized();
  if (q.w() < 0) q.coeffs() = -q.coeffs();  // shortest rotation
  const Vec3 v = q.vec();
  const double n = v.norm();
  if (n < kSmall) {
    // theta ~ 2n / w; phi = theta * v / n ~ (2 / w) (1 - n^2 / (3 w^2)) v
    const double w = q.w();
    return (2.0 / w) * (1.0 - n * n / (3.0 * w * w)) * v;
  }
  const double theta = 2.0 * std::atan2(n, q.w());
  return theta / n * v;
}

Vec3 Log(const Mat3& R) { return Log(Quat(R)); }

Mat3 RightJacobian(const Vec3& phi) {
  double a, b;
  JacobianCoeffs(phi.norm(), &a, &b);
  const Mat3 W = Hat(phi);
  return Mat3::Identity() - a * W + b * W * W;
}

Mat3 LeftJacobian(const Vec3& phi) { return RightJacobian(-phi); }

Mat3 RightJacobianInverse(const Vec3& phi) {
  const Mat3 W = Hat(phi);
  return Mat3::Identity() + 0.5 * W + InverseCoeff(phi.norm()) * W * W;
}

Mat3 LeftJacobianInverse(const Vec3& phi) { return RightJacobianInverse(-phi); }

Mat3 Orthonormalize(const Mat3& M) {
  Eigen::JacobiSVD<Mat3> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 R = svd.matrixU() * svd.matrixV().transpose();
  if (R.determinant() < 0) {
    Mat3 U = svd.matrixU();
    U.col(2) *= -1.0;
    R = U * svd.matrixV().transpose();
  }
  return R;
}
}  // namespace so3

SE3 SE3::Exp(const Vec6& xi) {
  const Vec3 rho = xi.head<3>();
  const Vec3 phi = xi.tail<3>();
  return SE3(so3::ExpQuat(phi), so3::LeftJacobian(phi) * rho);
}

Vec6 SE3::Log() const {
  Vec6 xi;
  const Vec3 phi = so3::Log(q_);
  xi.head<3>() = so3::LeftJacobianInverse(phi) * t_;
  xi.tail<3>() = phi;
  return xi;
}

Mat4 SE3::Matrix() const {
  Mat4 T = Mat4::Identity();
  T.topLeftCorner<3, 3>() = R();
  T.topRightCorner<3, 1>() = t_;
  return T;
}

SE3 SE3::Inverse() const {
  const Quat qi = q_.conjugate();
  return SE3(qi, -(qi * t_));
}

SE3 SE3::Plus(const Vec6& d) const {
  return SE3(q_ * so3::ExpQuat(d.tail<3>()), t_ + d.head<3>());
}

Vec6 SE3::Minus(const SE3& other) const {
  Vec6 d;
  d.head<3>() = t_ - other.t_;
  d.tail<3>() = so3::Log(other.q_.conjugate() * q_);
  return d;
}

Mat6 Adjoint(const SE3& T) {
  const Mat3 R = T.R();
  Mat6 A = Mat6::Zero();
  A.topLeftCorner<3, 3>() = R;
  A.topRightCorner<3, 3>() = Hat(T.t()) * R;
  A.bottomRightCorner<3, 3>() = R;
  return A;
}

}  // namespace dkvins
