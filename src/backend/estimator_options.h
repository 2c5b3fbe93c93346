// Options of the sliding-window estimator.
#pragma once
#include <string>

#include <yaml-cpp/yaml.h>

#include "core/config.h"
#include "core/option_fields.h"
#include "imu/preintegration_options.h"

namespace dkvins::backend {

enum class SensorMode { kStereoImu, kMonoImu, kStereo };
SensorMode ParseSensorMode(const std::string& s);  // stereo_imu | mono_imu | stereo
std::string ToString(SensorMode m);
inline bool UsesImu(SensorMode m) { return m != SensorMode::kStereo; }
inline bool UsesStereo(SensorMode m) { return m != SensorMode::kMonoImu; }

// estimator.type: which back-end runs (filter/make_estimator.h).
inline constexpr const char* kSlidingWindowType = "sliding_window";
inline constexpr const char* kMsckfType = "msckf";  // options in the `msckf:` block (filter/msckf_options.h)

struct EstimatorOptions {
  std::string type = kSlidingWindowType;  // sliding_window | msckf
  SensorMode mode = SensorMode::kStereoImu;
  int window_size = 10;                 // keyframes in the window (plus the newest frame)
  // Keyframe selection: parallax against the previous frames (pixels at focal_px) or too
  // few tracked features.
  double keyframe_parallax_px = 10.0;
  int keyframe_min_tracked = 20;
  double max_keyframe_interval_s = 0.5;
  // Parallax with the rotation between the two frames removed (from their current estimates):
  // rotation alone does not triangulate, so it does not make a keyframe.
  bool keyframe_parallax_rotation_compensated = false;
  double focal_px = 460.0;              // scales normalized residuals and thresholds to pixels
  double pixel_sigma = 1.5;
  double robust_loss_px = 1.0;          // Cauchy scale, in sigma units of the whitened residual
  // Fisheye lenses (kb4, ds, eucm): each observation's residual is whitened by the lens's own
  // pixels per normalized unit there (backend/observation_whitening.h); false: by focal_px
  // everywhere, as for pinhole lenses (which always are).
  bool whiten_by_lens = true;
  // Solver budget per frame.
  int max_iterations = 8;
  double max_solver_time_s = 0.05;
  int num_threads = 1;
  // The window's solver: "window" (window_solver.h: Levenberg-Marquardt, inverse depths
  // eliminated in closed form) or "ceres" (Ceres' DOGLEG with linear_solver below; the reference).
  std::string solver = "window";
  // Ceres linear solver (solver: ceres): dense_schur | sparse_schur | sparse_normal_cholesky | iterative_schur.
  std::string linear_solver = "dense_schur";
  // Triangulation.
  double min_triangulation_angle_deg = 0.3;
  double min_depth_m = 0.1;
  double max_depth_m = 50.0;
  int min_observations = 2;             // observations (left + right) for a feature to enter
  double outlier_threshold_px = 3.0;    // removed after each solve
  // Stationary frames (median feature motion below this) get a zero-velocity factor.
  bool zero_velocity_update = true;
  double static_parallax_px = 0.5;
  double zero_velocity_sigma = 0.005;   // m/s
  double zero_motion_sigma_m = 0.002;   // position change over a stationary interval
  double zero_motion_sigma_rad = 0.002; // rotation change over a stationary interval
  // Prior on the first state's velocity and biases (sigmas); velocity: static / moving start.
  double init_velocity_sigma_static = 0.05;   // m/s
  double init_velocity_sigma_moving = 5.0;    // m/s
  double init_gyro_bias_sigma = 0.05;         // rad/s
  double init_accel_bias_sigma = 0.2;         // m/s^2
  double init_velocity_sigma_sfm = 0.2;       // m/s, mono moving start (velocity from SfM alignment)
  // Gauge prior on the first state: position and yaw are unobservable, roll/pitch loosely held.
  double init_position_sigma_m = 1e-3;
  double init_roll_pitch_sigma_rad = 0.1;
  double init_yaw_sigma_rad = 1e-3;
  // At-rest test before initialization, on the IMU samples of the last init_imu_window_s.
  double init_imu_window_s = 2.0;             // (was "400 samples": 2 s at 200 Hz)
  int init_min_imu_samples = 10;
  double rest_max_accel_std = 2.0;            // m/s^2: rotor vibration, bounded loosely
  double rest_quiet_accel_std = 0.1;          // m/s^2: this quiet counts as at rest without the images
  double rest_gravity_tolerance = 0.3;        // m/s^2: | |mean accel| - 9.81 |
  double rest_max_gyro = 0.15;                // rad/s: mean gyro (its bias at rest)
  // Stereo-only motion prior by PnP RANSAC; rejected when far from the constant-velocity prediction.
  int pnp_min_points = 10;
  int pnp_min_inliers = 8;
  double pnp_reprojection_px = 3.0;
  double pnp_max_translation_m = 0.3;
  double pnp_max_rotation_rad = 0.35;
  // Failure detection: reset when exceeded.
  double max_speed_mps = 15.0;
  double max_accel_bias = 1.5;          // m/s^2
  double max_gyro_bias = 0.5;           // rad/s
  double max_position_jump_m = 2.0;     // between consecutive frames
  double max_imu_gap_s = 1.0;           // longer stretches without IMU samples re-initialize (IMU modes)
  int min_features_for_tracking = 6;    // features observed in the newest frame
  int max_bad_frames = 10;              // consecutive frames below min_features before reset
  // The dataset's IMU noise densities are multiplied by these (real platforms vibrate far
  // above the datasheet white noise; VINS-type systems inflate them similarly).
  double accel_noise_scale = 1.0;
  double gyro_noise_scale = 1.0;
  bool marginalization_prior = true;     // false: old states are simply dropped (for comparison)
  // Online calibration (issue 18). Camera-IMU time offset td, t_imu = t_cam + td: estimated as a
  // window parameter (observations moved along their image-plane velocity, Qin & Shen 2018) with
  // a prior td_s +- td_sigma_s; when not estimated td stays td_s (0: the clocks agree).
  bool estimate_td = false;
  double td_s = 0.0;
  double td_sigma_s = 0.01;
  // td is released only while the newest frame's features move faster than this (median, pixels
  // per second at focal_px): at rest the velocities are pixel noise, which fits the noise rather
  // than the clock and would stay in the marginalization prior. Low, because the first frames of
  // a slow start are the ones the prior keeps: with td held at td_s while they were fitted, td
  // then climbs slowly (easy seed 1, 20 s, +20 ms: ATE 1.68x the unshifted run at 20 px/s, 1.48x
  // at 5, the same from 0 to 5; aggressive and the real V1_01 tracks unchanged). In IMU modes the
  // td factors use the state's predicted velocity (Estimator::ObservationVelocity), ~0 at rest.
  double td_min_image_speed_px_s = 5.0;
  // Share of td's information in the marginalization prior that survives each keyframe's
  // marginalization (1: all; the memory of td spans ~1 / (1 - fade) keyframes): the prior's
  // older states were fitted while td was still far off (estimator_marginalize.cpp).
  double td_prior_fade = 0.97;
  // Extrinsics T_B_C of every camera as window parameters with a prior (the sensor.yaml value,
  // sigmas per axis), released only while the window rotates by extrinsic_min_rotation_deg
  // about each of two axes (otherwise they are unobservable and stay fixed).
  bool estimate_extrinsics = false;
  double extrinsic_sigma_m = 0.05;
  double extrinsic_sigma_rad = 0.05;
  double extrinsic_min_rotation_deg = 1.5;   // rms about the second axis (SecondAxisRotationDeg)
  imu::ImuPreintegrationOptions preintegration;

  // The one list of the YAML keys (core/option_fields.h); Save writes them in this order.
  template <class Self, class V>
  static void VisitFields(Self& o, V& v) {
    v("type", &o.type);
    v.Enum("mode", &o.mode, ParseSensorMode, ToString);
    v("window_size", &o.window_size);
    v("keyframe_parallax_px", &o.keyframe_parallax_px);
    v("keyframe_min_tracked", &o.keyframe_min_tracked);
    v("max_keyframe_interval_s", &o.max_keyframe_interval_s);
    v("keyframe_parallax_rotation_compensated", &o.keyframe_parallax_rotation_compensated);
    v("focal_px", &o.focal_px);
    v("pixel_sigma", &o.pixel_sigma);
    v("robust_loss_px", &o.robust_loss_px);
    v("whiten_by_lens", &o.whiten_by_lens);
    v("max_iterations", &o.max_iterations);
    v("max_solver_time_s", &o.max_solver_time_s);
    v("num_threads", &o.num_threads);
    v("solver", &o.solver);
    v("linear_solver", &o.linear_solver);
    v("min_triangulation_angle_deg", &o.min_triangulation_angle_deg);
    v("min_depth_m", &o.min_depth_m);
    v("max_depth_m", &o.max_depth_m);
    v("min_observations", &o.min_observations);
    v("outlier_threshold_px", &o.outlier_threshold_px);
    v("zero_velocity_update", &o.zero_velocity_update);
    v("static_parallax_px", &o.static_parallax_px);
    v("zero_velocity_sigma", &o.zero_velocity_sigma);
    v("zero_motion_sigma_m", &o.zero_motion_sigma_m);
    v("zero_motion_sigma_rad", &o.zero_motion_sigma_rad);
    v("init_velocity_sigma_static", &o.init_velocity_sigma_static);
    v("init_velocity_sigma_moving", &o.init_velocity_sigma_moving);
    v("init_gyro_bias_sigma", &o.init_gyro_bias_sigma);
    v("init_accel_bias_sigma", &o.init_accel_bias_sigma);
    v("init_velocity_sigma_sfm", &o.init_velocity_sigma_sfm);
    v("init_position_sigma_m", &o.init_position_sigma_m);
    v("init_roll_pitch_sigma_rad", &o.init_roll_pitch_sigma_rad);
    v("init_yaw_sigma_rad", &o.init_yaw_sigma_rad);
    v("init_imu_window_s", &o.init_imu_window_s);
    v("init_min_imu_samples", &o.init_min_imu_samples);
    v("rest_max_accel_std", &o.rest_max_accel_std);
    v("rest_quiet_accel_std", &o.rest_quiet_accel_std);
    v("rest_gravity_tolerance", &o.rest_gravity_tolerance);
    v("rest_max_gyro", &o.rest_max_gyro);
    v("pnp_min_points", &o.pnp_min_points);
    v("pnp_min_inliers", &o.pnp_min_inliers);
    v("pnp_reprojection_px", &o.pnp_reprojection_px);
    v("pnp_max_translation_m", &o.pnp_max_translation_m);
    v("pnp_max_rotation_rad", &o.pnp_max_rotation_rad);
    v("max_speed_mps", &o.max_speed_mps);
    v("max_accel_bias", &o.max_accel_bias);
    v("max_gyro_bias", &o.max_gyro_bias);
    v("max_position_jump_m", &o.max_position_jump_m);
    v("max_imu_gap_s", &o.max_imu_gap_s);
    v("min_features_for_tracking", &o.min_features_for_tracking);
    v("max_bad_frames", &o.max_bad_frames);
    v("accel_noise_scale", &o.accel_noise_scale);
    v("gyro_noise_scale", &o.gyro_noise_scale);
    v("marginalization_prior", &o.marginalization_prior);
    v("estimate_td", &o.estimate_td);
    v("td_s", &o.td_s);
    v("td_sigma_s", &o.td_sigma_s);
    v("td_min_image_speed_px_s", &o.td_min_image_speed_px_s);
    v("td_prior_fade", &o.td_prior_fade);
    v("estimate_extrinsics", &o.estimate_extrinsics);
    v("extrinsic_sigma_m", &o.extrinsic_sigma_m);
    v("extrinsic_sigma_rad", &o.extrinsic_sigma_rad);
    v("extrinsic_min_rotation_deg", &o.extrinsic_min_rotation_deg);
    v.Block("preintegration", &o.preintegration);
  }

  std::string Check() const;
  void Load(const ConfigNode& n);
  void Save(YAML::Node& n) const;
  bool operator==(const EstimatorOptions& o) const;
};

}  // namespace dkvins::backend
