#include "backend/pose_prior_factor.h"

#include "backend/parameter_blocks.h"

namespace dkvins::backend {

PosePriorFactor::PosePriorFactor(const SE3& T0, double sigma_p, double sigma_roll_pitch, double sigma_yaw)
    : T0_(T0) {
  w_ << Vec3::Constant(1.0 / sigma_p), 1.0 / sigma_roll_pitch, 1.0 / sigma_roll_pitch, 1.0 / sigma_yaw;
}

bool PosePriorFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const SE3 T = PoseFromBlock(parameters[0]);
  const Mat3 R = T.R();
  const Vec3 phi = so3::Log(Mat3(R * T0_.R().transpose()));
  Eigen::Map<Vec6> r(residuals);
  r.head<3>() = T.t() - T0_.t();
  r.tail<3>() = phi;
  r = w_.cwiseProduct(r);
  if (jacobians && jacobians[0]) {
    Eigen::Map<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> J(jacobians[0]);
    J.setZero();
    J.block<3, 3>(0, 0).setIdentity();
    J.block<3, 3>(3, 3) = so3::LeftJacobianInverse(phi) * R;
    J = w_.asDiagonal() * J;
  }
  return true;
}

}  // namespace dkvins::backend
