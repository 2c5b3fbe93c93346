// IMU measurements and ground-truth states from an analytic MotionModel.
//
//   gyro  = omega_B + b_g + n_g
//   accel = R_W_B^T (a_W - g_W) + b_a + n_a,   g_W = (0, 0, -9.81)
// Discrete white noise sigma_d = density * sqrt(rate); bias random walk
// b_{k+1} = b_k + rw * sqrt(1 / rate) * N(0, 1) per step (Kalibr / EuRoC convention).
#pragma once
#include <vector>

#include "core/measurements.h"
#include "sim/motion_model.h"
#include "sim/sim_options.h"

namespace dkvins::sim {

// Timestamps of sample k: start_time + k * round(1e9 / rate) ns, k = 0 .. floor(duration * rate).
std::vector<Timestamp> SampleTimes(Timestamp start_time, double duration_s, double rate_hz);

// Samples at o.imu_rate_hz over [0, o.duration_s]; *gt (optional) gets the ground-truth state
// (pose, velocity, the biases used for that sample) at the same stamps.
ImuSamples SynthesizeImu(const MotionModel& motion, const SimOptions& o,
                         std::vector<GroundTruthState>* gt = nullptr);

}  // namespace dkvins::sim
