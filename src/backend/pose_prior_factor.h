// Prior on a pose block fixing the gauge of visual-inertial odometry: position and yaw are
// unobservable, so without it the optimizer may rotate/shift the whole window freely.
// Residual (6): W * [p - p0; Log(R R0^T)] with the rotation error in the world frame, so its
// z component is (to first order) the yaw error. d/d(d_phi) Log(R Exp(d) R0^T) = Jl^-1(phi) R,
// because R Exp(d) R0^T = Exp(R d) R R0^T.
#pragma once
#include <ceres/sized_cost_function.h>

#include "core/lie.h"

namespace dkvins::backend {

class PosePriorFactor : public ceres::SizedCostFunction<6, 7> {
 public:
  // sigmas: position (m), world roll/pitch (rad), world yaw (rad).
  PosePriorFactor(const SE3& T0, double sigma_p, double sigma_roll_pitch, double sigma_yaw);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  SE3 T0_;
  Vec6 w_;
};

}  // namespace dkvins::backend
