# dkvins: stereo + IMU on UZH-FPV drone racing (the Snapdragon sequences, e.g.
# indoor_forward_3_snapdragon_with_gt/: 640x480 fisheye stereo at 30 Hz).
# Calibration comes from Kalibr's camchain-imucam-*.yaml + imu*.yaml of the matching calibration
# download (indoor_forward_calib_snapdragon/), put into the sequence folder or passed with
# --calib camchain.yaml --imu imu.yaml; their timeshift_cam_imu (-16.7 ms indoors) moves the image
# stamps onto the IMU clock. This file holds only estimator and front-end settings; the pixel
# scales (estimator.focal_px, frontend.ransac_focal_px) are left to the calibration (cam0's focal
# length at the image centre, ~278 px); features are kept within 60 deg of the optical axis.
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
