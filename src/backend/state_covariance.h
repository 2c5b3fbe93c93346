// Uncertainty of the newest state, for OUT/state.csv (both back-ends fill the same type).
//
// Error-state order of the 15 rows/columns (the state.csv column order):
//   [0,3) dp_W     position, world frame, additive
//   [3,6) dtheta   orientation, body frame: R_W_B = R_hat Exp(dtheta) (SE3::Plus, filter_state.h)
//   [6,9) dv_W     velocity, world frame   [9,12) dbg gyro bias   [12,15) dba accel bias
// Rows of states a mode does not estimate (velocity and biases without an IMU) are NaN.
//
// The sliding window's covariance is the marginal covariance of the newest frame's pose and
// speed-bias blocks in the last solve's problem (window factors + marginalization prior): the
// Gauss-Newton information J^T J at the solution (robust losses applied as Ceres applies them,
// residual block by residual block),
// the point blocks (inverse depths, one per residual at most) eliminated by Schur complement, the
// reduced state system (about 180 x 180) factored (LDLT) and solved for the frame's 15 columns.
#pragma once
#include <optional>
#include <vector>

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
// block (9 doubles; null without an IMU) in a solved problem. point_blocks: blocks of tangent
// size 1 that no residual shares (the inverse depths), eliminated first. nullopt when the
// information of the variable blocks is singular (or a residual holds two point blocks).
std::optional<Mat15> FrameCovariance(ceres::Problem* problem, const double* pose, const double* speed_bias,
                                     const std::vector<double*>& point_blocks);

}  // namespace dkvins::backend
