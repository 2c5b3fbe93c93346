// Ceres manifold for the 7-double pose block (see core/pose_block.h).
#pragma once
#include <ceres/manifold.h>

namespace dkvins {

class PoseManifold : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 7; }
  int TangentSize() const override { return 6; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  // [I6; 0]: factors provide tangent-space derivatives in the first 6 ambient columns.
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

}  // namespace dkvins
