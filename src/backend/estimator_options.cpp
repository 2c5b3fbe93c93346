#include "backend/estimator_options.h"

#include <cmath>

#include "core/error.h"

namespace dkvins::backend {

SensorMode ParseSensorMode(const std::string& s) {
  if (s == "stereo_imu") return SensorMode::kStereoImu;
  if (s == "mono_imu") return SensorMode::kMonoImu;
  if (s == "stereo") return SensorMode::kStereo;
  throw ConfigError("unknown sensor mode '" + s + "' (expected stereo_imu, mono_imu or stereo)");
}

std::string ToString(SensorMode m) {
  switch (m) {
    case SensorMode::kStereoImu: return "stereo_imu";
    case SensorMode::kMonoImu: return "mono_imu";
    case SensorMode::kStereo: return "stereo";
  }
  return "?";
}

std::string EstimatorOptions::Check() const {
  auto pos = [](double v) { return std::isfinite(v) && v > 0; };
  if (type != kSlidingWindowType && type != kMsckfType)
    return "type must be sliding_window or msckf (got '" + type + "')";
  if (type == kMsckfType && !UsesImu(mode)) return "type msckf needs mode stereo_imu or mono_imu";
  if (window_size < 3 || window_size > 50) return "window_size must be in [3, 50]";
  if (!pos(keyframe_parallax_px)) return "keyframe_parallax_px must be positive";
  if (!pos(max_keyframe_interval_s)) return "max_keyframe_interval_s must be positive";
  if (!pos(focal_px) || !pos(pixel_sigma) || !pos(robust_loss_px)) return "focal_px, pixel_sigma, robust_loss_px must be positive";
  if (max_iterations < 1) return "max_iterations must be >= 1";
  if (!pos(max_solver_time_s)) return "max_solver_time_s must be positive";
  if (num_threads < 1) return "num_threads must be >= 1";
  if (solver != "window" && solver != "ceres") return "solver must be window or ceres (got '" + solver + "')";
  if (linear_solver != "dense_schur" && linear_solver != "sparse_schur" && linear_solver != "sparse_normal_cholesky" &&
      linear_solver != "iterative_schur")
    return "linear_solver must be dense_schur, sparse_schur, sparse_normal_cholesky or iterative_schur (got '" +
           linear_solver + "')";
  if (!pos(min_depth_m) || !(max_depth_m > min_depth_m)) return "need 0 < min_depth_m < max_depth_m";
  if (!pos(outlier_threshold_px)) return "outlier_threshold_px must be positive";
  if (!pos(zero_motion_sigma_m) || !pos(zero_motion_sigma_rad)) return "zero_motion_sigma_* must be positive";
  if (!pos(zero_velocity_sigma) || !pos(static_parallax_px)) return "zero_velocity_sigma, static_parallax_px must be positive";
  if (!pos(max_speed_mps) || !pos(max_accel_bias) || !pos(max_gyro_bias) || !pos(max_position_jump_m) ||
      !pos(max_imu_gap_s))
    return "failure thresholds must be positive";
  if (!pos(init_velocity_sigma_static) || !pos(init_velocity_sigma_moving) || !pos(init_gyro_bias_sigma) ||
      !pos(init_accel_bias_sigma))
    return "init_*_sigma must be positive";
  if (!pos(init_velocity_sigma_sfm) || !pos(init_position_sigma_m) || !pos(init_roll_pitch_sigma_rad) ||
      !pos(init_yaw_sigma_rad))
    return "init_velocity_sigma_sfm, init_position_sigma_m, init_roll_pitch_sigma_rad, init_yaw_sigma_rad must be positive";
  if (!pos(init_imu_window_s)) return "init_imu_window_s must be positive (seconds)";
  if (init_min_imu_samples < 2) return "init_min_imu_samples must be >= 2";
  if (!pos(rest_max_accel_std) || !pos(rest_quiet_accel_std) || !pos(rest_gravity_tolerance) || !pos(rest_max_gyro))
    return "rest_max_accel_std, rest_quiet_accel_std, rest_gravity_tolerance, rest_max_gyro must be positive";
  if (pnp_min_points < 4 || pnp_min_inliers < 4) return "pnp_min_points and pnp_min_inliers must be >= 4";
  if (!pos(pnp_reprojection_px) || !pos(pnp_max_translation_m) || !pos(pnp_max_rotation_rad))
    return "pnp_reprojection_px, pnp_max_translation_m, pnp_max_rotation_rad must be positive";
  if (!pos(accel_noise_scale) || !pos(gyro_noise_scale)) return "accel_noise_scale, gyro_noise_scale must be positive";
  if (min_observations < 2) return "min_observations must be >= 2";
  if (!(std::isfinite(td_s) && std::abs(td_s) < 1.0)) return "td_s must be a finite time offset below 1 s";
  if (!pos(td_sigma_s)) return "td_sigma_s must be positive (seconds)";
  if (!(std::isfinite(td_min_image_speed_px_s) && td_min_image_speed_px_s >= 0))
    return "td_min_image_speed_px_s must be >= 0";
  if (!(td_prior_fade > 0.0 && td_prior_fade <= 1.0)) return "td_prior_fade must be in (0, 1]";
  if (!pos(extrinsic_sigma_m) || !pos(extrinsic_sigma_rad) || !pos(extrinsic_min_rotation_deg))
    return "extrinsic_sigma_m, extrinsic_sigma_rad, extrinsic_min_rotation_deg must be positive";
  return preintegration.Check();
}

void EstimatorOptions::Load(const ConfigNode& n) {
  LoadFields(n, this);
  const std::string err = Check();
  if (!err.empty()) throw ConfigError(n.file() + ": " + (n.KeyPath("").empty() ? "" : n.KeyPath("") + ": ") + err);
}

void EstimatorOptions::Save(YAML::Node& n) const { SaveFields(*this, n); }

bool EstimatorOptions::operator==(const EstimatorOptions& o) const { return FieldsEqual(*this, o); }

}  // namespace dkvins::backend
