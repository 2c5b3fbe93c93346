# dkvins: stereo + IMU on TUM-VI (the 512x512 release, e.g. dataset-room1_512_16/).
# Calibration is the folder's own dso/camchain.yaml + dso/imu_config.yaml (Kalibr, equidistant
# lenses), found by `dkvins run` (or --calib camchain.yaml --imu imu.yaml, or Basalt's
# tumvi_512_ds_calib.json); this file holds only estimator and front-end settings. The pixel
# scales (estimator.focal_px, frontend.ransac_focal_px) are left to the calibration: cam0's focal
# length at the image centre, ~190 px; features are kept within 60 deg of the optical axis
# (configs/sim/stereo_imu_fisheye.yaml, the simulated TUM-VI rig: 80 deg, which the lens-whitened
# residuals make pay off there; left at 60 here until real TUM-VI data is measured).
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
  max_ray_angle_deg: 60.0
loop:
  enabled: true
  exclude_recent_s: 5.0
  min_score: 0.05
  min_inliers: 20
  extra_fast_corners: 150
  mode: 4dof
