# dkvins: monocular + IMU (cam0 only) on EuRoC-format data, MSCKF filter back-end.
# Calibration (intrinsics, distortion, T_BS, IMU noise) is read from the dataset's
# mav0/*/sensor.yaml files; this file holds only estimator and front-end settings.
estimator:
  type: msckf       # filter back-end (src/filter); sliding_window is the default
  mode: mono_imu
  window_size: 10
  keyframe_parallax_px: 10.0
  pixel_sigma: 1.5
  max_iterations: 8
  max_solver_time_s: 0.05
  # The filter weighs the IMU by these densities alone (no window re-linearization): 2x the
  # datasheet values (EqVIO V1_01 mono: 4.9 cm ATE vs 5.5 cm at 1x with 15 clones).
  accel_noise_scale: 2.0
  gyro_noise_scale: 2.0
msckf:
  # Multi-state constraint Kalman filter (src/filter/msckf.h); the estimator block above still
  # holds the shared options (mode, focal_px, noise scales, failure thresholds, the
  # sliding-window initializer that seeds the filter).
  max_clones: 15
  first_estimate_jacobians: true
  pixel_sigma: 1.0
  min_observations: 3
  max_features_per_update: 60
  # SLAM features (see stereo_imu_msckf.yaml): EqVIO V1_01 30 s 4.5 -> 3.7 cm; feature sim 15 s
  # seeds 1-6 mean ATE 15.6 -> 11.9 mm with the hand-over covariance below (docs/msckf.md). Off by
  # default: on the rendered 40 s easy sequence with KLT 10 of them cost ATE, 1.50 -> 2.13 cm.
  max_slam_features: 0
  zero_velocity_update: true
  init_settle_frames: 10
  # The filter starts from the initializer's covariance of the hand-over frame (handover_covariance.h,
  # the default): feature sim seeds 1-6 mean ATE 21.7 -> 11.9 mm, worst ratio 8.1 -> 6.3x.
  init_covariance_from_window: true
frontend:
  # The KLT speed settings of stereo_imu.yaml / mono_imu.yaml (issue 14; the filter had kept the
  # slower defaults: window 21, 0.01 px / 30 iterations, stereo back-check, corners every frame).
  # Rendered 40 s, deterministic, msckf ATE cm seeds 1 / 2 / 3, defaults -> these: easy stereo
  # 0.69 / 0.52 / 0.38 -> 0.52 / 0.60 / 0.45, aggressive 0.77 / 0.63 -> 0.60 / 0.81, easy mono
  # 1.50 / 1.23 / 1.18 -> 1.28 / 1.36 / 1.16; CPU per frame 35-45 % less (easy stereo seed 1
  # 22.4 -> 14.6 ms, mono 18.8 -> 10.6 ms; dkvins_bench_vio --backend msckf --deterministic).
  klt_window: 15
  klt_epsilon: 0.03
  klt_max_iterations: 10
  stereo_back_check: false
  detect_min_missing: 10
  max_features: 150
  min_distance: 30
  stereo: false
loop:
  # Loop closure and relocalization (OUT/trajectory_loop.tum). The default vocabulary
  # vocab/orb_default.bin is built by `bash scripts/build.sh` (target vocab_default) and found next
  # to the dkvins executable; when it is missing, one warning says so and loop closure is off.
  enabled: true
  exclude_recent_s: 5.0
  min_score: 0.05
  min_inliers: 20
  extra_fast_corners: 150
  mode: 4dof
