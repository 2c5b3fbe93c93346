// Options of the MSCKF filter back-end (`msckf:` block of a run config; estimator.type: msckf).
// The shared options (mode, focal_px, noise scales, failure thresholds, initialization) stay in
// backend::EstimatorOptions: the filter reads them from there.
#pragma once
#include <string>

#include <yaml-cpp/yaml.h>

#include "core/config.h"
#include "core/option_fields.h"

namespace dkvins::filter {

struct MsckfOptions {
  int max_clones = 11;                  // cloned poses in the window (the oldest is marginalized)
  bool first_estimate_jacobians = true; // FEJ (Li & Mourikis 2013): keeps yaw and position unobservable
  double pixel_sigma = 1.0;             // measurement noise, px at estimator.focal_px
  int min_observations = 3;             // rays (left + right) for a feature update
  int max_features_per_update = 60;     // longest tracks first
  double max_triangulation_rms_px = 3.0;  // triangulated features with a larger reprojection RMS are dropped
  double min_triangulation_angle_deg = 0.5;  // parallax between the rays (stereo included)
  double chi2_probability = 0.95;       // per-feature gate of the Mahalanobis test
  // Pinhole lenses (radtan, none) too are whitened per observation by the lens Jacobian
  // (backend/observation_whitening.h does it for fisheye lenses only): the front end's pixel noise
  // is isotropic in the distorted image, and EuRoC's radtan (k1 -0.28) maps it to 1.4-2.4x the
  // variance in the normalized plane towards the image edges (feature sim, true sigma: gate
  // d2 / dof 1.75 with the single W, ~1 with this). Needs estimator.whiten_by_lens.
  bool whiten_pinhole_by_lens = false;
  // Stereo with estimate_extrinsics: while either camera's extrinsic rotation sigma (largest axis)
  // is above this, each stereo track is used as its two cameras' tracks (msckf_update.cpp); 0: off.
  // Off by default: 0.02 recovers cam0 2 deg / 3 cm off on gentle motion with 1.4 instead of 4.8 cm
  // ATE, but costs correct extrinsics on a sparse scene (15 s easy, 600 landmarks: 12.8 mm, over
  // MsckfRunner.OnlineCalibration...'s 1 cm bound).
  double per_camera_extrinsic_sigma_rad = 0.0;
  // SLAM features (slam_feature.h): tracks that span the whole window are kept in the state, up to
  // this many (0: pure MSCKF), and updated by each later observation until lost or gated out.
  int max_slam_features = 0;
  // Zero-velocity update: frames whose features move less than static_parallax_px (median)
  // while the IMU is quiet get v = 0 and no-motion measurements and no clone.
  bool zero_velocity_update = true;
  double static_parallax_px = 0.5;
  double static_max_gyro = 0.05;        // rad/s, bias-corrected mean rate over the interval
  double zero_velocity_sigma = 0.01;    // m/s
  double zero_motion_sigma_m = 0.001;   // position change over a static interval
  double zero_motion_sigma_rad = 0.001; // rotation change over a static interval
  // Initialization: the sliding-window estimator's initializers run until it has tracked this
  // many frames; its newest state seeds the filter.
  int init_settle_frames = 10;
  // Initial covariance at the hand-over (sigmas).
  double init_position_sigma_m = 1e-3;
  double init_yaw_sigma_rad = 1e-3;
  double init_roll_pitch_sigma_rad = 0.02;
  double init_velocity_sigma = 0.1;     // m/s
  double init_gyro_bias_sigma = 0.01;   // rad/s
  double init_accel_bias_sigma = 0.1;   // m/s^2
  // Or (handover_covariance.h) the initializer's covariance of the hand-over frame, its variances
  // times init_window_covariance_scale, each sigma at least init_min_*; yaw and position as above.
  // Chosen on the feature sim (docs/msckf.md): scale 1 with these floors; a larger scale costs
  // mono ATE (4: mean 2x), smaller floors leave the filter overconfident in velocity and gyro bias.
  bool init_covariance_from_window = true;
  double init_window_covariance_scale = 1.0;
  double init_min_roll_pitch_sigma_rad = 0.002;
  double init_min_velocity_sigma = 0.05;      // m/s
  double init_min_gyro_bias_sigma = 0.005;    // rad/s
  double init_min_accel_bias_sigma = 0.05;    // m/s^2

  // The one list of the YAML keys (core/option_fields.h).
  template <class Self, class V>
  static void VisitFields(Self& o, V& v) {
    v("max_clones", &o.max_clones);
    v("first_estimate_jacobians", &o.first_estimate_jacobians);
    v("pixel_sigma", &o.pixel_sigma);
    v("min_observations", &o.min_observations);
    v("max_features_per_update", &o.max_features_per_update);
    v("max_triangulation_rms_px", &o.max_triangulation_rms_px);
    v("min_triangulation_angle_deg", &o.min_triangulation_angle_deg);
    v("chi2_probability", &o.chi2_probability);
    v("whiten_pinhole_by_lens", &o.whiten_pinhole_by_lens);
    v("per_camera_extrinsic_sigma_rad", &o.per_camera_extrinsic_sigma_rad);
    v("max_slam_features", &o.max_slam_features);
    v("zero_velocity_update", &o.zero_velocity_update);
    v("static_parallax_px", &o.static_parallax_px);
    v("static_max_gyro", &o.static_max_gyro);
    v("zero_velocity_sigma", &o.zero_velocity_sigma);
    v("zero_motion_sigma_m", &o.zero_motion_sigma_m);
    v("zero_motion_sigma_rad", &o.zero_motion_sigma_rad);
    v("init_settle_frames", &o.init_settle_frames);
    v("init_position_sigma_m", &o.init_position_sigma_m);
    v("init_yaw_sigma_rad", &o.init_yaw_sigma_rad);
    v("init_roll_pitch_sigma_rad", &o.init_roll_pitch_sigma_rad);
    v("init_velocity_sigma", &o.init_velocity_sigma);
    v("init_gyro_bias_sigma", &o.init_gyro_bias_sigma);
    v("init_accel_bias_sigma", &o.init_accel_bias_sigma);
    v("init_covariance_from_window", &o.init_covariance_from_window);
    v("init_window_covariance_scale", &o.init_window_covariance_scale);
    v("init_min_roll_pitch_sigma_rad", &o.init_min_roll_pitch_sigma_rad);
    v("init_min_velocity_sigma", &o.init_min_velocity_sigma);
    v("init_min_gyro_bias_sigma", &o.init_min_gyro_bias_sigma);
    v("init_min_accel_bias_sigma", &o.init_min_accel_bias_sigma);
  }

  std::string Check() const;
  void Load(const ConfigNode& n);
  void Save(YAML::Node& n) const;
  bool operator==(const MsckfOptions& o) const;
};

}  // namespace dkvins::filter
