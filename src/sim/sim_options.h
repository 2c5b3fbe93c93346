// Options of the simulator (trajectory, IMU, images, feature-level mode).
#pragma once
#include <cstdint>
#include <string>

#include "core/measurements.h"
#include "core/time.h"
#include "sim/sim_cameras.h"

namespace dkvins::sim {

enum class TrajectoryKind {
  kEasy,        // ~0.7 m/s, gentle rotations (like EuRoC V1_01)
  kAggressive,  // ~2 m/s, rotations up to ~3 rad/s (like MH_04 / V2_03)
  kLoop,        // a closed figure traversed 3 times: revisits the start twice
};
TrajectoryKind ParseTrajectoryKind(const std::string& name);  // throws ConfigError
std::string ToString(TrajectoryKind kind);

enum class SceneKind {
  kRoom,        // every surface textured (sim/texture.h)
  kLowTexture,  // walls, floor and ceiling nearly uniform with a few shapes; the boxes textured
};
SceneKind ParseSceneKind(const std::string& name);  // throws ConfigError
std::string ToString(SceneKind kind);

struct SimOptions {
  // Motion.
  TrajectoryKind trajectory = TrajectoryKind::kEasy;
  double duration_s = 40.0;
  std::uint32_t seed = 1;
  double static_s = 1.0;  // motionless start
  double blend_s = 1.5;   // then a C3 ramp into the motion
  Timestamp start_time = 1000000000000000000;  // ns of the first sample

  // IMU (EuRoC ADIS16448 densities by default).
  double imu_rate_hz = 200.0;
  ImuNoise imu_noise_model;
  bool imu_gravity = true;  // false: accel = R^T a_W (no gravity), for tests
  bool imu_noise = true;    // white noise sigma = density * sqrt(rate)
  bool imu_bias = true;     // initial bias + random walk sigma = rw * sqrt(1/rate) per step
  double initial_gyro_bias_sigma = 0.003;   // rad/s, per axis
  double initial_accel_bias_sigma = 0.03;   // m/s^2, per axis

  // Images.
  SceneKind scene = SceneKind::kRoom;
  SimCamera camera = SimCamera::kRadtan;  // the stereo rig's lens model (sim/sim_cameras.h)
  double camera_rate_hz = 20.0;
  double image_noise_sigma = 2.0;  // grey levels, 0 = none
  double blur_exposure_ms = 0.0;   // motion blur exposure time (0 = off), centred on the stamp
  int blur_samples = 0;            // sub-frames averaged when blurring; 0 = one per 2 ms (3..16)
  bool exposure_changes = false;   // smoothly varying gain over time
  bool exposure_jumps = false;     // gain held for 2 s, then a step (auto-exposure): ImageGain
  bool low_light = false;          // dark, noisy images
  double low_light_gain = 0.25;    // the gain of low_light
  int png_compression = 1;         // 0..9
  int threads = 2;                 // render threads (output is identical for any count)
  double texel_size_m = 0.005;     // scene texture resolution

  // Feature-level mode.
  int num_landmarks = 4000;
  double pixel_noise_sigma = 0.0;  // px, on the raw pixel; normalized coords follow from it
  double outlier_fraction = 0.0;   // fraction of observations replaced by random pixels

  // Camera clock offset (sim/camera_time_shift.h): camera stamps are written as the true (IMU
  // clock) time + this; IMU and ground truth stay in the IMU clock, so td = -shift.
  double cam_time_shift_ms = 0.0;
  // Rolling shutter (sim/rolling_shutter.h): time between consecutive rows' exposures, us (0 = global).
  double line_delay_us = 0.0;

  bool progress = true;  // percent to stderr

  // Switches off IMU noise and bias and image noise.
  void DisableNoise();
  std::string Check() const;  // "" if valid
};

}  // namespace dkvins::sim
