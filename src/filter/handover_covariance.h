// The filter's initial IMU covariance at the hand-over from the sliding-window initializer.
//
// The window's marginal covariance of the hand-over frame (backend::Estimator::
// LatestStateCovariance, state_covariance.h order) carries what the initializer knows, and above
// all the correlation of tilt, velocity and accelerometer bias that a static start leaves. It is
// known to be overconfident (tests/filter/state_covariance_consistency_test.cpp: mean NEES up to
// 18 per 3-vector), so it is scaled (msckf.init_window_covariance_scale, on the variances) and
// each standard deviation floored (msckf.init_min_*_sigma). The gauge is the filter's: yaw (about
// world z) and position keep msckf.init_yaw_sigma_rad / init_position_sigma_m, uncorrelated.
// Without a usable window covariance the fixed msckf.init_*_sigma diagonal is used.
#pragma once
#include <optional>

#include "backend/state_covariance.h"
#include "core/types.h"
#include "filter/msckf_options.h"

namespace dkvins::filter {

// The fixed diagonal (msckf.init_*_sigma), roll/pitch/yaw about world axes, in the filter's
// error order (dtheta body, dp, dv, dbg, dba).
backend::Mat15 FixedHandoverCovariance(const Mat3& R_W_B, const MsckfOptions& o);

// The window's covariance made the filter's start (above); the fixed one when `window` is
// nullopt, has a non-finite entry or is not positive definite. Filter error order.
backend::Mat15 HandoverCovariance(const Mat3& R_W_B, const std::optional<backend::Mat15>& window,
                                  const MsckfOptions& o);

}  // namespace dkvins::filter
