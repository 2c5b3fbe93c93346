# dkvins: stereo + IMU on EuRoC-format data, MSCKF filter back-end.
# Calibration (intrinsics, distortion, T_BS, IMU noise) is read from the dataset's
# mav0/*/sensor.yaml files; this file holds only estimator and front-end settings.
estimator:
  type: msckf       # filter back-end (src/filter); sliding_window is the default
  mode: stereo_imu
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
  # Rendered 40 s easy, KLT (docs/msckf.md): a 1.5 px triangulation RMS bound drops the KLT tracks
  # that drift (seeds 1-3 ATE 8.3 / 5.1 / 4.1 -> 7.4 / 5.3 / 3.7 mm), and 1.5 px, the sliding
  # window's sigma, with it 6.9 / 5.2 / 3.8 mm (aggressive seed 1 8.3 -> 7.7 mm).
  pixel_sigma: 1.5
  max_triangulation_rms_px: 1.5
  min_observations: 3
  max_features_per_update: 60
  # SLAM features (tracks spanning the window kept in the state, anchored inverse depth). Feature
  # sim 15 s seeds 1-6 (dkvins_bench_msckf_slam): mean ATE 4.8 / 3.8 / 3.4 mm at 0 / 10 / 25,
  # worst ratio to the sliding window 2.04 / 1.51 / 1.18x, estimator 1.0-2.0 / 1.7-3.3 / 3.8-8.3 ms.
  # Off by default: on the rendered 40 s sequences with KLT (dkvins_bench_vio --backend msckf
  # --deterministic) 10 of them cost ATE, easy 0.83 -> 0.92 cm, aggressive 0.83 -> 1.36 cm, and
  # back-end time, 2.4 -> 3.6 ms per frame.
  max_slam_features: 0
  zero_velocity_update: true
  init_settle_frames: 10
  # The fixed init_*_sigma start, not the initializer's covariance (docs/msckf.md, "The hand-over
  # covariance"): stereo does not need it (feature sim seeds 1-6 unchanged, worst 1.51x) and the
  # 20 s calibration sim loses with it (ATE 4.3 -> 6.3 mm).
  init_covariance_from_window: false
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
  # Stereo LK of a track matched in the previous frame starts at its last disparity and searches
  # pyramid levels 0-1 (failures: the full search from infinite depth). 40 s sim, deterministic,
  # loop off, ATE cm seeds 1 / 2 unchanged within 0.02 (stereo_imu easy 0.49 / 0.34 -> 0.49 / 0.35,
  # aggressive 0.66 / 0.89 -> 0.66 / 0.88, stereo easy 0.97 / 0.73 -> 0.95 / 0.73; msckf easy 0.52 /
  # 0.60, aggressive 0.60 / 0.81 -> 0.60 / 0.80); KLT 69.3 -> 61.3 M instructions per frame
  # (callgrind, 200 frames of easy; bench/README.md).
  stereo_seeded_levels: 1
  detect_min_missing: 10
  max_features: 150
  min_distance: 30
  stereo: true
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
