// Residuals of the pose graph (see pose_graph.h for the formulation).
#pragma once
#include <cmath>

#include <ceres/autodiff_manifold.h>
#include <ceres/sized_cost_function.h>

#include "core/lie.h"

namespace dkvins::loop {

template <typename T>
T WrapAngleT(const T& a) {
  T b = a;
  while (b > T(M_PI)) b -= T(2.0 * M_PI);
  while (b <= T(-M_PI)) b += T(2.0 * M_PI);
  return b;
}

// 1-D yaw manifold: plus wraps to (-pi, pi] so the angle stays normalized.
struct YawPlus {
  template <typename T>
  bool Plus(const T* x, const T* delta, T* out) const {
    out[0] = WrapAngleT(x[0] + delta[0]);
    return true;
  }
  template <typename T>
  bool Minus(const T* y, const T* x, T* out) const {
    out[0] = WrapAngleT(y[0] - x[0]);
    return true;
  }
};
using YawManifold = ceres::AutoDiffManifold<YawPlus, 1, 1>;

// 4-DoF edge: blocks p_i (3), yaw_i (1), p_j (3), yaw_j (1); residual (r_t, r_yaw) whitened.
struct FourDofEdgeCost {
  FourDofEdgeCost(const Vec3& dp, double dyaw, double sigma_t, double sigma_yaw)
      : dp_(dp), dyaw_(dyaw), wt_(1.0 / sigma_t), wy_(1.0 / sigma_yaw) {}
  template <typename T>
  bool operator()(const T* pi, const T* yi, const T* pj, const T* yj, T* r) const {
    const T c = cos(yi[0]), s = sin(yi[0]);
    const T dx = pj[0] - pi[0], dy = pj[1] - pi[1], dz = pj[2] - pi[2];
    // R_z(yaw_i)^T (p_j - p_i)
    r[0] = T(wt_) * (c * dx + s * dy - T(dp_.x()));
    r[1] = T(wt_) * (-s * dx + c * dy - T(dp_.y()));
    r[2] = T(wt_) * (dz - T(dp_.z()));
    r[3] = T(wy_) * WrapAngleT(yj[0] - yi[0] - T(dyaw_));
    return true;
  }
  Vec3 dp_;
  double dyaw_, wt_, wy_;
};

// 6-DoF edge on two 7-double pose blocks [t, q(xyzw)] with the project's PoseManifold
// (right rotation perturbation): analytic tangent-space Jacobians in the first 6 columns.
//   e_t = R_i^T (p_j - p_i) - dt,  e_r = Log(dR^T R_i^T R_j)
//   de_t/dp_i = -R_i^T, de_t/dp_j = R_i^T, de_t/dphi_i = [R_i^T (p_j - p_i)]x
//   de_r/dphi_j = Jr^-1(e_r), de_r/dphi_i = -Jr^-1(e_r) R_j^T R_i
class SixDofEdgeCost : public ceres::SizedCostFunction<6, 7, 7> {
 public:
  SixDofEdgeCost(const SE3& T_i_j, double sigma_t, double sigma_rot)
      : T_ij_(T_i_j), wt_(1.0 / sigma_t), wr_(1.0 / sigma_rot) {}
  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override;

 private:
  SE3 T_ij_;
  double wt_, wr_;
};

}  // namespace dkvins::loop
