# dkvins: stereo + IMU with 512x512 fisheye lenses (TUM-VI's, `dkvins sim --camera kb4|ds|eucm`).
# Calibration is read from the dataset's sensor.yaml files (or --calib); this file holds the
# estimator and front-end settings of configs/euroc/stereo_imu.yaml with the pixel scales of a
# fisheye: the lens's focal length at the image centre (~190 px for TUM-VI's, EuRoC's 460 in the
# EuRoC configs), and features kept within 80 deg of the optical axis: the estimator weighs each
# observation by the lens's pixels per normalized unit there (estimator.whiten_by_lens,
# backend/observation_whitening.h), so the outer ring counts by its pixel noise, and corners are
# detected only inside that cone (frontend/ray_angle_mask.h). Measured with
# scripts/bench_layouts.sh (20 s easy, seeds 1-3): 60 deg without the lens weighting (the former
# setting) kb4 / ds / eucm 6.9 / 8.1 / 8.2 mm, 80 deg with it 5.1 / 5.1 / 4.7 mm (pinhole 4.3).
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
  max_ray_angle_deg: 80.0
loop:
  enabled: true
  exclude_recent_s: 5.0
  min_score: 0.05
  min_inliers: 20
  extra_fast_corners: 150
  mode: 4dof
