// Zero-velocity factor for stationary frames: r = v_W / sigma on the speed-bias block.
// With the IMU factors it makes the accelerometer bias and attitude observable while the
// platform stands still (no parallax, so no visual constraint on motion).
#pragma once
#include <ceres/sized_cost_function.h>

namespace dkvins::backend {

class ZeroVelocityFactor : public ceres::SizedCostFunction<3, 9> {
 public:
  explicit ZeroVelocityFactor(double sigma_mps) : inv_sigma_(1.0 / sigma_mps) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const double* sb = parameters[0];
    for (int i = 0; i < 3; ++i) residuals[i] = inv_sigma_ * sb[i];
    if (jacobians && jacobians[0]) {
      double* J = jacobians[0];  // 3 x 9 row-major
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 9; ++c) J[r * 9 + c] = (r == c) ? inv_sigma_ : 0.0;
    }
    return true;
  }

 private:
  double inv_sigma_;
};

}  // namespace dkvins::backend
