// A robust loss folded into a residual and its Jacobians, as Ceres' Corrector does (Triggs et
// al., "Bundle Adjustment - A Modern Synthesis", sec. 4.3): with s = |r|^2 and rho(s),
//   J~ = sqrt(rho') (I - alpha r r^T / s) J,   r~ = sqrt(rho') / (1 - alpha) r,
//   alpha = 1 - sqrt(1 + 2 s rho'' / rho')   (rho'' > 0 only),
// so that J~^T r~ = rho' J^T r and J~^T J~ = J^T (rho' I + 2 rho'' r r^T) J. Shared by the window
// solver and the marginalization, so the prior's Hessian is the one the solve used.
#pragma once
#include <cmath>

#include <ceres/loss_function.h>
#include <Eigen/Core>

namespace dkvins::backend {

struct LossCorrection {
  bool no_information = false;  // rho' <= 0 (beyond a redescending loss' cutoff): drop the term
  double sqrt_rho1 = 1.0;
  double alpha_over_s = 0.0;    // 0: plain scaling
  double residual_scale = 1.0;  // sqrt(rho') / (1 - alpha)
};

inline LossCorrection CorrectionFor(const ceres::LossFunction& loss, double s) {
  double rho[3];
  loss.Evaluate(s, rho);
  LossCorrection c;
  if (!(rho[1] > 0.0)) {
    c.no_information = true;
    return c;
  }
  c.sqrt_rho1 = std::sqrt(rho[1]);
  double alpha = 0.0;
  if (s > 0.0 && rho[2] > 0.0) alpha = 1.0 - std::sqrt(1.0 + 2.0 * s * rho[2] / rho[1]);
  c.alpha_over_s = alpha != 0.0 ? alpha / s : 0.0;
  c.residual_scale = c.sqrt_rho1 / (1.0 - alpha);
  return c;
}

// J <- sqrt(rho') (I - alpha r r^T / s) J, column by column (no temporary r^T J).
template <typename Jacobian, typename Residual>
void CorrectJacobianAlongResidual(const LossCorrection& c, const Residual& r, Jacobian& J) {
  for (Eigen::Index k = 0; k < J.cols(); ++k) {
    const double along_r = c.alpha_over_s * r.dot(J.col(k));
    J.col(k) = c.sqrt_rho1 * (J.col(k) - along_r * r);
  }
}

// J (rows of r) corrected in place; r is the residual before its own correction. Small, so that
// the common case (a plain scaling: Cauchy, Huber) inlines into the linearization loops.
template <typename Jacobian, typename Residual>
inline void CorrectJacobian(const LossCorrection& c, const Residual& r, Jacobian&& J) {
  if (c.no_information) {
    J.setZero();
  } else if (c.alpha_over_s != 0.0) {
    CorrectJacobianAlongResidual(c, r, J);
  } else {
    J *= c.sqrt_rho1;
  }
}

template <typename Residual>
void CorrectResidual(const LossCorrection& c, Residual&& r) {
  if (c.no_information)
    r.setZero();
  else
    r *= c.residual_scale;
}

}  // namespace dkvins::backend
