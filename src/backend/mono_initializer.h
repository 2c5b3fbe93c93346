// Dynamic monocular visual-inertial initialization: vision-only SfM over the window
// (visual_sfm.h), then visual-inertial alignment (Qin et al., VINS-Mono, T-RO 2018, sec. V-B;
// Mur-Artal & Tardos, VI ORB-SLAM, RA-L 2017, sec. IV):
//  (a) gyroscope bias: min_bg sum_k |Log(dR_k(bg)^T R_c0_B(k-1)^T R_c0_Bk)|^2 with
//      dR_k(bg) ~= dR_k Exp(J_R_bg (bg - bg_lin)), linear least squares (twice, repropagating);
//  (b) linear alignment: per-frame body velocities v_Bk, gravity g_c0 and scale s from
//      dp_k = R_{k-1}^T (s (pbar_Ck - pbar_C(k-1)) - (R_k - R_{k-1}) p_B_C) - v_B(k-1) T - R_{k-1}^T g T^2 / 2
//      dv_k = R_{k-1}^T R_k v_Bk - v_B(k-1) - R_{k-1}^T g T
//      (R_k = R_c0_Bk, pbar: SfM camera positions in c0, up to scale);
//  (c) gravity refinement on the sphere |g| = 9.81: g = |g| g_hat + B w with B a tangent basis
//      at g_hat, re-solve (v, w, s), re-normalize, a few times;
//  (d) checks: s > 0, ||g_b| - 9.81| small, residual RMS small, plausible gyro bias.
// Accelerometer bias: by default estimated in (c) to first order (J_p_ba, J_v_ba) under a
// zero-mean prior (VI ORB-SLAM style); estimate_accel_bias = false assumes zero (VINS-Mono).
// Window: ~10 frames spanning >= ~2 s (e.g. keyframes 0.25 s apart); with 0.15 s spacing
// (1.35 s) the scale error on the simulator reaches 5-15 %.
#pragma once
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "backend/feature_manager.h"
#include "backend/visual_sfm.h"
#include "core/lie.h"
#include "core/measurements.h"
#include "imu/nav_state.h"
#include "imu/preintegration.h"

namespace dkvins::backend {

struct MonoInitOptions {
  SfmOptions sfm;
  double gravity_norm = kGravityMps2;  // m/s^2
  double max_gravity_norm_error = 1.0;  // | |g| from the linear solve - gravity_norm |, m/s^2
  int gravity_refine_iterations = 4;
  double min_scale = 1e-3;              // metres per SfM unit
  double max_alignment_rms = 0.1;       // RMS of the refined linear system (m, m/s per row)
  double max_gyro_bias = 0.2;           // rad/s, plausibility
  double max_interval_s = 1.0;          // longer preintegration intervals are refused
  // Estimate the accelerometer bias in the refinement step (VI ORB-SLAM style) with a zero-mean
  // prior of this sigma; otherwise it is assumed zero (VINS-Mono).
  bool estimate_accel_bias = true;
  double accel_bias_prior_sigma = 0.05; // m/s^2 (0.03..0.2 tried on the simulator: 0.05 balances scale and tilt)
  double alignment_row_sigma = 1e-3;    // nominal noise of the alignment rows (m, m/s), weighs the prior

  std::string Check() const;  // "" when valid
};

struct MonoInitResult {
  bool ok = false;
  std::string reason;  // why it failed ("" when ok)

  // Per input frame, in a gravity-aligned world (z up, gravity (0, 0, -gravity_norm)), with the
  // first frame at the origin and yaw 0. Metric positions, world velocities, the estimated gyro
  // bias, zero accelerometer bias.
  std::vector<imu::NavState> states;
  Vec3 gyro_bias = Vec3::Zero();
  Vec3 accel_bias = Vec3::Zero();
  double scale = 0.0;               // metres per SfM unit
  Vec3 gravity_c0 = Vec3::Zero();   // refined gravity in the SfM reference camera frame
  double gravity_norm_linear = 0.0; // |g| from step (b), before refinement
  double alignment_rms = 0.0;       // of the refined linear system
  // Feature positions (metric) in the world, for features the SfM triangulated.
  std::map<FeatureId, Vec3> points_W;
  // preintegrations[k] = input[k] re-integrated with the estimated gyro bias (copies; the inputs
  // are not modified); preintegrations[0] is the input's (may be null).
  std::vector<std::shared_ptr<imu::Preintegration>> preintegrations;
  SfmResult sfm;
};

// frames[k]: observations of window frame k (oldest first); preintegrations[k]: IMU from frame
// k-1 to frame k (index 0 unused, may be null; all others required); T_B_C: left camera in body.
// Returns ok = false with a reason on bad or degenerate input (never throws on data); throws
// ConfigError when the options fail Check().
MonoInitResult InitializeMonoInertial(const std::vector<FrameObservations>& frames,
                                      const std::vector<std::shared_ptr<imu::Preintegration>>& preintegrations,
                                      const SE3& T_B_C, const MonoInitOptions& options = {});

// The alignment steps (a)-(d) alone, on an SfM solution (camera poses in the frame c0 of camera
// l, positions up to scale; points_c0 optional). InitializeMonoInertial = SolveVisualSfm + this.
MonoInitResult AlignVisualInertial(const SfmResult& sfm,
                                   const std::vector<std::shared_ptr<imu::Preintegration>>& preintegrations,
                                   const SE3& T_B_C, const MonoInitOptions& options = {});

// Sets the inverse depth (in the anchor's left camera, as FeatureManager stores it) of every track
// whose id the initializer triangulated, using the initialized states: state i is the frame
// window[i] (the keys given to ObservationsFromTracks). Tracks whose point lands behind the anchor
// or outside [min_depth, max_depth], or whose anchor is not in `window`, are left without depth.
// Returns the number of depths set.
int ApplyInitialDepths(const MonoInitResult& result, const SE3& T_B_C, const std::vector<FrameKey>& window,
                       FeatureManager* features, double min_depth = 0.1, double max_depth = 100.0);

}  // namespace dkvins::backend
