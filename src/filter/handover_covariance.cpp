#include "filter/handover_covariance.h"

#include <Eigen/Cholesky>

namespace dkvins::filter {
namespace {

using backend::Mat15;
using Vec15 = Eigen::Matrix<double, 15, 1>;

// Error-state rotation body -> world in the filter order: dtheta_W = R dtheta_B, the rest as is.
Mat15 BodyToWorldRotation(const Mat3& R_W_B) {
  Mat15 T = Mat15::Identity();
  T.topLeftCorner<3, 3>() = R_W_B;
  return T;
}

// state_covariance.h order (dp, dtheta, ...) -> filter_state.h order (dtheta, dp, ...).
Mat15 ToFilterOrder(const Mat15& P_csv) {
  Eigen::PermutationMatrix<15> swap;  // swaps the first two 3-blocks (its own inverse)
  swap.indices() << 3, 4, 5, 0, 1, 2, 6, 7, 8, 9, 10, 11, 12, 13, 14;
  return swap * P_csv * swap.transpose();
}

}  // namespace

Mat15 FixedHandoverCovariance(const Mat3& R_W_B, const MsckfOptions& o) {
  Vec15 sig;
  const double rp = o.init_roll_pitch_sigma_rad;
  sig << rp, rp, o.init_yaw_sigma_rad, Vec3::Constant(o.init_position_sigma_m), Vec3::Constant(o.init_velocity_sigma),
      Vec3::Constant(o.init_gyro_bias_sigma), Vec3::Constant(o.init_accel_bias_sigma);
  const Mat15 P_W = sig.cwiseAbs2().asDiagonal();
  const Mat15 T = BodyToWorldRotation(R_W_B);
  return T.transpose() * P_W * T;
}

Mat15 HandoverCovariance(const Mat3& R_W_B, const std::optional<Mat15>& window, const MsckfOptions& o) {
  if (!window || !window->allFinite() || Eigen::LLT<Mat15>(*window).info() != Eigen::Success)
    return FixedHandoverCovariance(R_W_B, o);
  const Mat15 T = BodyToWorldRotation(R_W_B);
  Mat15 P_W = T * ToFilterOrder(*window) * T.transpose() * o.init_window_covariance_scale;
  // Gauge: yaw (world z, row 2) and position (rows 3-5) are the filter's, uncorrelated.
  const double gauge_sigma[4] = {o.init_yaw_sigma_rad, o.init_position_sigma_m, o.init_position_sigma_m,
                                 o.init_position_sigma_m};
  for (int k = 0; k < 4; ++k) {
    const int i = k + 2;
    P_W.row(i).setZero();
    P_W.col(i).setZero();
    P_W(i, i) = gauge_sigma[k] * gauge_sigma[k];
  }
  // Floors: raising a diagonal entry keeps the matrix positive definite.
  Vec15 floor = Vec15::Zero();
  floor.head<2>().setConstant(o.init_min_roll_pitch_sigma_rad);
  floor.segment<3>(6).setConstant(o.init_min_velocity_sigma);
  floor.segment<3>(9).setConstant(o.init_min_gyro_bias_sigma);
  floor.segment<3>(12).setConstant(o.init_min_accel_bias_sigma);
  for (int i = 0; i < 15; ++i) P_W(i, i) = std::max(P_W(i, i), floor(i) * floor(i));
  return T.transpose() * P_W * T;
}

}  // namespace dkvins::filter
