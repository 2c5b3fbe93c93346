# dkvins: stereo + IMU on EuRoC-format data with the xfeat learned front-end (XFeat + LighterGlue,
# real weights from ../shared/models/xfeat)
# (MatchingTracker over a LibTorch model exported by `cmake --build build --target models`;
# models are searched in learned.model_dir, $DKVINS_MODEL_DIR, <exe dir>/models, <build>/models).
# Calibration is read from the dataset's mav0/*/sensor.yaml files.
estimator:
  mode: stereo_imu
  # 7 keyframes as stereo_imu.yaml (issue 14). 40 s, deterministic, ATE cm, window 10 -> 7:
  # clean seeds 1 / 2 / 3 0.70 / 0.44 / 0.70 -> 0.64 / 0.40 / 0.76, fast_blur 1.21 -> 1.15,
  # low_light 0.65 -> 0.59 (KLT at 7: 0.44 / 0.36 / 0.37, 1.35, 0.59).
  window_size: 7
  keyframe_parallax_px: 10.0
  pixel_sigma: 1.5
  max_iterations: 8
  max_solver_time_s: 0.05
frontend:
  tracker: xfeat
  max_features: 150
  min_distance: 30
  stereo: true
  match_radius_px: 80
  stereo_band_px: 1.0
  ransac_threshold_px: 1.0
  # Lucas-Kanade refinement of the matched keypoints (temporal and stereo; docs/models.md).
  refine_lk: true
  refine_window: 21
  refine_max_px: 4.0
  equalization: none
  # Descriptor frames (the network on both images, descriptor matching) every 8th frame, or sooner
  # when fewer than half of max_features tracks are left; LK follows the tracks in between
  # (matching_tracker.cpp). Simulated easy 40 s, deterministic: XFeat+NN ATE 1.54 -> 0.73 cm
  # (KLT 0.91) at 41 CPU ms per frame instead of ~200 (scripts/bench_degraded_vio.sh, issue 16).
  describe_interval: 8
  # LK between descriptor frames as the KLT config: 15 px window, stop at 0.03 px / 10 iterations
  # (defaults 21 / 0.01 / 30; refine_lk keeps its refine_window with the same stop). 40 s, deterministic, ATE cm: clean seed 1 0.82 -> 0.72,
  # seed 2 0.71 -> 0.44 (KLT 0.49 / 0.35); fast_blur 1.08 -> 1.26, low_light 0.58 -> 0.66, both
  # still below KLT (1.55 / 0.70). docs/learned_frontends.md, "the levers measured".
  klt_window: 15
  klt_epsilon: 0.03
  klt_max_iterations: 10
  describe_below_tracked: 0.5
  skip_ransac_for_learned_matcher: false
  learned:
    variant: ""
    device: cpu
    threads: 2
    max_keypoints: 512
    score_threshold: 0.0
    candidate_factor: 4
    subpixel_radius: 2      # XFeat: soft-argmax of the heat in a 5x5 window (ALIKED refines in its model)
    min_score_ratio: 0.0    # candidates weaker than this x the budget-th score do not fill the grid
    grid_cell_px: 64
    matcher: lightglue
    nn_max_distance: 1.0
    nn_ratio: 1.0
    depth_confidence: 0.95
    width_confidence: 0.99
    filter_threshold: 0.1
    # Right observations on descriptor frames by LK from the left point (as between them and as
    # KLT), not by LighterGlue on right keypoints: the network runs on the left image only. 40 s,
    # deterministic, ATE cm: clean seeds 1 / 2 / 3 0.72 / 0.44 / 0.79 -> 0.70 / 0.44 / 0.70 (KLT
    # 0.49 / 0.35 / 0.43), fast_blur 1.26 -> 1.21, low_light 0.66 -> 0.65 (KLT 1.55 / 0.70).
    # docs/learned_frontends.md, "the clean gap: stereo by LK, the remaining levers".
    stereo_matching: lk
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
