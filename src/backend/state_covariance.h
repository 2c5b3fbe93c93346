// Uncertainty of the newest state, for OUT/state.csv (both back-ends fill the same type).
//
// Error-state order of the 15 rows/columns (the state.csv column order):
//   [0,3) dp_W     position, world frame, additive
//   [3,6) dtheta   orientation, body frame: R_W_B = R_hat Exp(dtheta) (SE3::Plus, filter_state.h)
//   [6,9) dv_W     velocity, world frame   [9,12) dbg gyro bias   [12,15) dba accel bias
// Rows of states a mode does not estimate (velocity and biases without an IMU) are NaN.
//
// The sliding window's covariance is the marginal covariance of the newest frame's pose and
// speed-bias blocks in the last solve's residuals (window factors + marginalization prior): the
// Gauss-Newton information J^T J at the solution with the inverse depths eliminated by Schur
// complement, the reduced state system (about 180 x 180) factored (LDLT) and solved for the
// frame's 15 columns (window_solver.h: MarginalCovariance, the solver's own linearization).
#pragma once
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "backend/residual_term.h"
#include "backend/window_solver.h"

#include "core/types.h"


namespace dkvins::backend {

using Mat15 = Eigen::Matrix<double, 15, 15>;
using Vec15 = Eigen::Matrix<double, 15, 1>;
constexpr int kCovPos = 0, kCovTheta = 3, kCovVel = 6, kCovBg = 9, kCovBa = 12;

// Square roots of the diagonal (NaN where the variance is NaN or negative).
Vec15 StdDevOf(const Mat15& P);

// Marginal covariance of one frame's pose (a pose state, tangent (dp, dtheta)) and speed-bias
// state (-1 without an IMU: its rows stay NaN), indices into states. nullopt when the information
// of the free states is singular, or a residual holds two scalar blocks that are not states.
std::optional<Mat15> FrameCovariance(const std::vector<SolverState>& states, const std::vector<ResidualTerm>& residuals,
                                     int pose, int speed_bias);

}  // namespace dkvins::backend
