// Factors for stationary intervals (detected from the images: no feature motion).
//
// ZeroVelocityFactor: r = v_W / sigma on the speed-bias block of a stationary frame.
// ZeroMotionFactor:   r = [p_j - p_i; Log(R_i^T R_j)] / sigma between the two frames that
//   bound a stationary interval. Without it a monocular system at rest has only the IMU to
//   hold its position, and vibration integrated over a long interval walks it away.
//   Jacobians (tangent d = (d_t, d_phi), rotation perturbed on the right):
//     d r_q / d phi_j = Jr^-1(r_q),  d r_q / d phi_i = -Jl^-1(r_q)
//   since Log(Exp(-a) Exp(r) Exp(b)) ~ r - Jl^-1(r) a + Jr^-1(r) b.
#pragma once
#include <ceres/sized_cost_function.h>

namespace dkvins::backend {

class ZeroVelocityFactor : public ceres::SizedCostFunction<3, 9> {
 public:
  explicit ZeroVelocityFactor(double sigma_mps) : inv_sigma_(1.0 / sigma_mps) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  double inv_sigma_;
};

class ZeroMotionFactor : public ceres::SizedCostFunction<6, 7, 7> {
 public:
  ZeroMotionFactor(double sigma_p, double sigma_rot) : inv_sigma_p_(1.0 / sigma_p), inv_sigma_r_(1.0 / sigma_rot) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  double inv_sigma_p_, inv_sigma_r_;
};

}  // namespace dkvins::backend
