#include "backend/stationary_factors.h"

#include <Eigen/Core>

#include "backend/parameter_blocks.h"

namespace dkvins::backend {

bool ZeroVelocityFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const double* sb = parameters[0];
  for (int i = 0; i < 3; ++i) residuals[i] = inv_sigma_ * sb[i];
  if (jacobians && jacobians[0]) {
    Eigen::Map<Eigen::Matrix<double, 3, 9, Eigen::RowMajor>> J(jacobians[0]);
    J.setZero();
    J.leftCols<3>() = inv_sigma_ * Mat3::Identity();
  }
  return true;
}

bool ZeroMotionFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const SE3 Ti = PoseFromBlock(parameters[0]), Tj = PoseFromBlock(parameters[1]);
  const Vec3 rq = so3::Log(Quat(Ti.so3().conjugate() * Tj.so3()));
  Eigen::Map<Vec6> r(residuals);
  r.head<3>() = inv_sigma_p_ * (Tj.t() - Ti.t());
  r.tail<3>() = inv_sigma_r_ * rq;
  if (jacobians) {
    if (jacobians[0]) {
      Eigen::Map<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> J(jacobians[0]);
      J.setZero();
      J.block<3, 3>(0, 0) = -inv_sigma_p_ * Mat3::Identity();
      J.block<3, 3>(3, 3) = -inv_sigma_r_ * so3::LeftJacobianInverse(rq);
    }
    if (jacobians[1]) {
      Eigen::Map<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> J(jacobians[1]);
      J.setZero();
      J.block<3, 3>(0, 0) = inv_sigma_p_ * Mat3::Identity();
      J.block<3, 3>(3, 3) = inv_sigma_r_ * so3::RightJacobianInverse(rq);
    }
  }
  return true;
}

}  // namespace dkvins::backend
