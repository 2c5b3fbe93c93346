# dkvins: stereo + IMU on EuRoC-format data with the akaze descriptor front-end
# (MatchingTracker: detect + describe every frame, brute-force matching with Lowe's ratio test,
# fundamental-matrix RANSAC, stereo matches inside the calibrated epipolar band).
# Calibration is read from the dataset's mav0/*/sensor.yaml files.
estimator:
  mode: stereo_imu
  window_size: 10
  keyframe_parallax_px: 10.0
  pixel_sigma: 1.5
  max_iterations: 8
  max_solver_time_s: 0.05
frontend:
  tracker: akaze
  max_features: 150
  min_distance: 30
  stereo: true
  match_candidates: 1500
  match_radius_px: 80
  stereo_band_px: 1.0
  # Keypoints of coarse pyramid levels are quantised to the level's pixel size: a 1 px
  # RANSAC threshold drops many true ORB matches (measured on EuRoC: 57 vs 15 per frame).
  ransac_threshold_px: 2.0
  equalization: clahe
  blur_sigma: 0.0
  descriptor:
    ratio: 0.7
    cross_check: false
loop:
  # Loop closure and relocalization (OUT/trajectory_loop.tum). The default vocabulary
  # vocab/orb_default.bin is built by `bash scripts/build.sh` (target vocab_default) and found next
  # to the dkvins executable; when it is missing, one warning says so and loop closure is off.
  # Keyframes are described with ORB at the tracked corners (as for KLT), which fits that
  # vocabulary whatever this front-end's own descriptors are.
  enabled: true
  descriptor: orb
  exclude_recent_s: 5.0
  min_score: 0.05
  min_inliers: 20
  extra_fast_corners: 150
  mode: 4dof
