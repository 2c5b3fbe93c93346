// IMU propagation of the filter: the nominal state by midpoint integration and the error-state
// transition Phi with its discrete noise Q.
//
// One step between samples a and b (dt = b.t - a.t), w = (a.gyro + b.gyro)/2 - bg,
// f = (a.accel + b.accel)/2 - ba, M = Exp(w dt / 2) (midpoint attitude):
//   R' = R Exp(w dt),  a_W = R M f + g,  v' = v + a_W dt,  p' = p + v dt + a_W dt^2 / 2.
// Phi is the exact Jacobian of this discrete map in the error state of filter_state.h (the
// continuous error-state model d(dtheta)/dt = -[w]x dtheta - dbg - n_g,
// d(dv)/dt = -R [f]x dtheta - R dba - R n_a, integrated over the step). The white noise enters
// like the bias error (n_g like dbg, n_a like dba) with variance density^2 / dt; the bias random
// walks add density^2 dt. Q of an interval is the sum of the steps' Q carried through Phi.
//
// First-estimate Jacobians (Li & Mourikis 2013): over an interval [t_k, t_k+1], the blocks of Phi
// that the unobservable directions (global position, yaw) pass through are rewritten with the
// first estimates at both ends, x_k|k-1 (before the update at t_k) and x_k+1|k:
//   Phi_thth = R_k+1^T R_k,  Phi_vth = -[v_k+1 - v_k - g dt]x R_k,
//   Phi_pth = -[p_k+1 - p_k - v_k dt - g dt^2 / 2]x R_k,
// so that Phi N(x_k) = N(x_k+1) for the null space N of ImuNullspace.
#pragma once
#include "core/measurements.h"
#include "filter/filter_state.h"

namespace dkvins::filter {

struct ImuPropagation {
  ImuState state;                 // at the last sample's time
  Mat15 Phi = Mat15::Identity();  // d(error at the end) / d(error at the start)
  Mat15 Q = Mat15::Zero();        // discrete process noise of the interval
};

// One midpoint step from a to b (a.t <= b.t); x.t is replaced by b.t.
ImuState StepImu(const ImuState& x, const ImuSample& a, const ImuSample& b, const ImuNoise& noise, Mat15* Phi,
                 Mat15* Q);

// Propagates over `samples` (sorted; the first at x.t, as imu::SamplesInInterval cuts them).
ImuPropagation PropagateImu(const ImuState& x, const ImuSamples& samples, const ImuNoise& noise);

// Rewrites Phi of the interval [fej_start.t, end.t] with first estimates (see the header).
void ApplyFirstEstimates(const ImuState& fej_start, const ImuState& end, Mat15* Phi);

// d(IMU pose error)/d(time) at x, in the error state of filter_state.h: R(t + dt) = R Exp(w_B dt),
// p(t + dt) = p + v_W dt, so (w_B, v_W) with w_B = gyro - bg (gyro: the raw rate at x.t). The
// clone's Jacobian on the time offset td (Li & Mourikis 2014).
Vec6 CloneTimeJacobian(const ImuState& x, const Vec3& gyro);

// Unobservable directions of the IMU error state at x: columns 0-2 global translation, 3 yaw.
Eigen::Matrix<double, 15, 4> ImuNullspace(const ImuState& x);

}  // namespace dkvins::filter
