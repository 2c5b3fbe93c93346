// SO(3) and SE(3) on Eigen.
//
// Conventions (used everywhere in dkvins):
//  * Poses are named by what they map: T_W_B maps body coordinates into the world,
//    p_W = T_W_B * p_B. T_B_C is the camera in the body.
//  * SO(3): Exp/Log are the exponential/log maps of rotation vectors.
//    Right Jacobian Jr(phi): Exp(phi + d) ~= Exp(phi) Exp(Jr(phi) d).
//    Left Jacobian  Jl(phi): Exp(phi + d) ~= Exp(Jl(phi) d) Exp(phi);  Jl(phi) = Jr(-phi).
//  * SE(3): tangent vector xi = (rho, phi) (translation first). Exp uses the left
//    Jacobian: t = Jl(phi) rho.
//  * Manifold plus/minus for optimisation (the "Pose" manifold used by the back end):
//    rotation perturbed on the right, translation additive:
//      T [+] d = (R Exp(d_phi), t + d_t),   d = (d_t, d_phi).
#pragma once
#include "core/types.h"

namespace dkvins {

Mat3 Hat(const Vec3& v);
Vec3 Vee(const Mat3& m);

namespace so3 {
Mat3 Exp(const Vec3& phi);
Quat ExpQuat(const Vec3& phi);
Vec3 Log(const Mat3& R);
Vec3 Log(const Quat& q);
Mat3 RightJacobian(const Vec3& phi);
Mat3 RightJacobianInverse(const Vec3& phi);
Mat3 LeftJacobian(const Vec3& phi);
Mat3 LeftJacobianInverse(const Vec3& phi);
// Nearest rotation matrix (SVD projection), for matrices read from files.
Mat3 Orthonormalize(const Mat3& M);
}  // namespace so3

// Rigid transform. Rotation kept as a unit quaternion.
class SE3 {
 public:
  SE3() : q_(Quat::Identity()), t_(Vec3::Zero()) {}
  SE3(const Quat& q, const Vec3& t) : q_(q.normalized()), t_(t) {}
  SE3(const Mat3& R, const Vec3& t) : q_(Quat(R).normalized()), t_(t) {}
  explicit SE3(const Mat4& T) : SE3(Mat3(T.topLeftCorner<3, 3>()), Vec3(T.topRightCorner<3, 1>())) {}

  static SE3 Identity() { return SE3(); }
  static SE3 Exp(const Vec6& xi);  // xi = (rho, phi)
  Vec6 Log() const;

  const Quat& so3() const { return q_; }
  Quat& so3() { return q_; }
  Mat3 R() const { return q_.toRotationMatrix(); }
  const Vec3& t() const { return t_; }
  Vec3& t() { return t_; }
  Mat4 Matrix() const;

  SE3 Inverse() const;
  SE3 operator*(const SE3& o) const { return SE3(q_ * o.q_, t_ + q_ * o.t_); }
  Vec3 operator*(const Vec3& p) const { return q_ * p + t_; }

  // Manifold plus/minus (right rotation perturbation, additive translation), d = (d_t, d_phi).
  SE3 Plus(const Vec6& d) const;
  Vec6 Minus(const SE3& other) const;  // returns d with other.Plus(d) == *this

 private:
  Quat q_;
  Vec3 t_;
};

// Adjoint of T for the (rho, phi) ordering: Exp(Ad_T xi) = T Exp(xi) T^-1.
Mat6 Adjoint(const SE3& T);

}  // namespace dkvins
