// Sensor measurement value types shared by readers, simulator and estimator.
#pragma once
#include <string>
#include <vector>

#include "core/lie.h"
#include "core/time.h"
#include "core/types.h"

namespace dkvins {

// One IMU reading in the IMU/body frame: angular rate (rad/s) and specific force (m/s^2).
// At rest the accelerometer reads +9.81 along the up axis (EuRoC convention).
struct ImuSample {
  Timestamp t = 0;
  Vec3 gyro = Vec3::Zero();
  Vec3 accel = Vec3::Zero();
};
using ImuSamples = std::vector<ImuSample>;

// Continuous-time noise densities as in Kalibr / EuRoC sensor.yaml.
struct ImuNoise {
  double gyro_noise_density = 1.6968e-04;   // rad/s/sqrt(Hz)
  double gyro_random_walk = 1.9393e-05;     // rad/s^2/sqrt(Hz)
  double accel_noise_density = 2.0000e-3;   // m/s^2/sqrt(Hz)
  double accel_random_walk = 3.0000e-3;     // m/s^3/sqrt(Hz)
  double rate_hz = 200.0;
  std::string Check() const;
};

// Full ground-truth state of the body in the world at time t.
struct GroundTruthState {
  Timestamp t = 0;
  SE3 T_W_B;
  Vec3 v_W = Vec3::Zero();
  Vec3 gyro_bias = Vec3::Zero();
  Vec3 accel_bias = Vec3::Zero();
};

// Magnitude of gravity (m/s^2), and gravity in the world frame (z up).
constexpr double kGravityMps2 = 9.81;
inline Vec3 GravityW() { return Vec3(0.0, 0.0, -kGravityMps2); }

}  // namespace dkvins
