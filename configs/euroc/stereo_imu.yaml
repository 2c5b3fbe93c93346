# dkvins: stereo + IMU on EuRoC-format data.
# Calibration (intrinsics, distortion, T_BS, IMU noise) is read from the dataset's
# mav0/*/sensor.yaml files; this file holds only estimator and front-end settings.
estimator:
  mode: stereo_imu
  window_size: 10
  keyframe_parallax_px: 10.0
  pixel_sigma: 1.5
  max_iterations: 8
  max_solver_time_s: 0.05
frontend:
  max_features: 150
  min_distance: 30
  stereo: true
