// Uncertainty of the newest state, for OUT/state.csv (both back-ends fill the same type).
//
// Error-state order of the 15 rows/columns (the state.csv column order):
//   [0,3) dp_W     position, world frame, additive
//   [3,6) dtheta   orientation, body frame: R_W_B = R_hat Exp(dtheta) (SE3::Plus, filter_state.h)
//   [6,9) dv_W     velocity, world frame   [9,12) dbg gyro bias   [12,15) dba accel bias
// Rows of states a mode does not estimate (velocity and biases without an IMU) are NaN.
//
// The sliding window's covariance is the marginal covariance of the newest frame's pose and
// speed-bias blocks in the last solve's problem (window factors + marginalization prior), by
// ceres::Covariance (sparse QR of the Jacobian at the solution, robust losses applied).
#pragma once
#include <optional>

#include <Eigen/Core>

#include "core/types.h"

namespace ceres {
class Problem;
}

namespace dkvins::backend {

using Mat15 = Eigen::Matrix<double, 15, 15>;
using Vec15 = Eigen::Matrix<double, 15, 1>;
constexpr int kCovPos = 0, kCovTheta = 3, kCovVel = 6, kCovBg = 9, kCovBa = 12;

// Square roots of the diagonal (NaN where the variance is NaN or negative).
Vec15 StdDevOf(const Mat15& P);

// Marginal covariance of one frame's pose (7-double block, tangent (dp, dtheta)) and speed-bias
// block (9 doubles; null without an IMU) in a solved problem; nullopt when the problem's
// Jacobian is rank deficient (Ceres cannot compute it). Both blocks must be in the problem.
std::optional<Mat15> FrameCovariance(ceres::Problem* problem, const double* pose, const double* speed_bias);

}  // namespace dkvins::backend
