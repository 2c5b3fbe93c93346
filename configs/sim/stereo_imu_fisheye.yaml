# dkvins: stereo + IMU with 512x512 fisheye lenses (TUM-VI's, `dkvins sim --camera kb4|ds|eucm`).
# Calibration is read from the dataset's sensor.yaml files (or --calib); this file holds the
# estimator and front-end settings of configs/euroc/stereo_imu.yaml with the pixel scales of a
# fisheye: the lens's focal length at the image centre (~190 px for TUM-VI's, EuRoC's 460 in the
# EuRoC configs), and features kept within 60 deg of the optical axis, where the estimator's
# normalized coordinates stretch at most 4x (they grow without bound towards 90 deg).
estimator:
  mode: stereo_imu
  window_size: 10
  keyframe_parallax_px: 10.0
  pixel_sigma: 1.5
  focal_px: 190.0
  max_iterations: 8
  max_solver_time_s: 0.05
frontend:
  max_features: 150
  min_distance: 30
  stereo: true
  ransac_focal_px: 190.0
  max_ray_angle_deg: 60.0
loop:
  enabled: true
  exclude_recent_s: 5.0
  min_score: 0.05
  min_inliers: 20
  extra_fast_corners: 150
  mode: 4dof
