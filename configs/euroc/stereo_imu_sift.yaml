# dkvins: stereo + IMU on EuRoC-format data with the sift descriptor front-end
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
  tracker: sift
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
