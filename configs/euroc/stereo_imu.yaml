# dkvins: stereo + IMU on EuRoC-format data.
# Calibration (intrinsics, distortion, T_BS, IMU noise) is read from the dataset's
# mav0/*/sensor.yaml files; this file holds only estimator and front-end settings.
estimator:
  mode: stereo_imu
  # 7 keyframes (default 10; issue 14): the estimator takes 49.4 -> 33.6 M instructions per
  # frame (callgrind, easy seed 1), and every stereo_imu case measured is more accurate but one
  # (easy seed 2, +0.01 cm). 40 s sims, deterministic, loop off, ATE cm, window 10 -> 7: easy
  # seeds 1/2/3 0.49/0.35/0.43 -> 0.44/0.36/0.37, aggressive 0.66/0.88/0.78 -> 0.57/0.85/0.76;
  # the degraded renderings of scripts/bench_degraded_vio.sh (loop on) fast_blur 1.55 -> 1.35,
  # low_light 0.69 -> 0.59, exposure_jumps 0.79 -> 0.73, low_texture 0.65 -> 0.61. mono_imu and
  # stereo keep 10 (window 8 cost them 10-15 %).
  window_size: 7
  keyframe_parallax_px: 10.0
  pixel_sigma: 1.5
  max_iterations: 8
  max_solver_time_s: 0.05
  # Online calibration (issue 18), off: EuRoC's cameras and IMU are hardware-synchronized and
  # calibrated. estimate_td: camera-IMU time offset (t_imu = t_cam + td) with a prior td_s +-
  # td_sigma_s; estimate_extrinsics: T_B_C released while the window rotates about two axes.
  estimate_td: false
  td_s: 0.0
  td_sigma_s: 0.01
  estimate_extrinsics: false
  extrinsic_sigma_m: 0.05
  extrinsic_sigma_rad: 0.05
frontend:
  # For speed (issue 14): LK window 15 px (default 21), no backward LK for stereo (the epipolar
  # check rejects the outliers), new corners only once 10 features are missing (the detector
  # scores the whole image each time). 40 s sim seed 1, deterministic, ATE stereo_imu easy
  # 0.66 -> 0.57 cm, aggressive 0.78 -> 0.76 cm, mono_imu easy 1.03 -> 0.98 cm; KLT instructions
  # per frame 170 -> 111 M (callgrind, bench/README.md). LK stops at 0.03 px or 10 iterations
  # (default 0.01 px, 30): ATE stereo_imu easy 0.49 -> 0.49 cm, aggressive 0.71 -> 0.66 cm,
  # mono_imu easy 0.93 -> 0.99 cm; KLT 80 -> 72 M instructions per frame (60 frames of easy).
  klt_window: 15
  klt_epsilon: 0.03
  klt_max_iterations: 10
  # Whose LK: opencv (cv::calcOpticalFlowPyrLK) or own (lk_core.h: the same algorithm, stops and
  # units, exact integer sums, AVX2). own: LK 32.0 -> 5.6 M instructions per frame, whole process
  # 137.8 -> 110.5 (callgrind, 200 frames of easy), points within ~1e-4 px of OpenCV's; the
  # deterministic ATE moves as for any change of a few tracks (seeds 1-4, cm: stereo_imu easy
  # 0.49 / 0.35 / 0.43 / 0.32 -> 0.53 / 0.34 / 0.64 / 0.38, aggressive 0.66 / 0.88 / 0.78 / 0.92 ->
  # 0.74 / 1.01 / 0.61 / 0.95; opencv with klt_epsilon 0.0299: -40 % to +29 %; bench/README.md):
  # not all within +10 %, so opencv stays the default.
  lk_implementation: opencv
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
