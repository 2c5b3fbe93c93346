#include "filter/msckf_options.h"

#include <cmath>

namespace dkvins::filter {

std::string MsckfOptions::Check() const {
  auto pos = [](double v) { return std::isfinite(v) && v > 0; };
  if (max_clones < 2 || max_clones > 40) return "max_clones must be in [2, 40]";
  if (!pos(pixel_sigma)) return "pixel_sigma must be positive";
  if (min_observations < 2) return "min_observations must be >= 2";
  if (max_features_per_update < 1) return "max_features_per_update must be >= 1";
  if (!pos(max_triangulation_rms_px) || !pos(min_triangulation_angle_deg))
    return "max_triangulation_rms_px and min_triangulation_angle_deg must be positive";
  if (!(chi2_probability > 0 && chi2_probability < 1)) return "chi2_probability must be in (0, 1)";
  if (!(per_camera_extrinsic_sigma_rad >= 0)) return "per_camera_extrinsic_sigma_rad must be >= 0";
  if (max_slam_features < 0 || max_slam_features > 500) return "max_slam_features must be in [0, 500]";
  if (!pos(static_parallax_px) || !pos(static_max_gyro) || !pos(zero_velocity_sigma) || !pos(zero_motion_sigma_m) ||
      !pos(zero_motion_sigma_rad))
    return "static_parallax_px, static_max_gyro, zero_velocity_sigma, zero_motion_sigma_* must be positive";
  if (init_settle_frames < 1) return "init_settle_frames must be >= 1";
  if (!pos(init_position_sigma_m) || !pos(init_yaw_sigma_rad) || !pos(init_roll_pitch_sigma_rad) ||
      !pos(init_velocity_sigma) || !pos(init_gyro_bias_sigma) || !pos(init_accel_bias_sigma))
    return "init_*_sigma must be positive";
  if (!pos(init_window_covariance_scale)) return "init_window_covariance_scale must be positive";
  if (!pos(init_min_roll_pitch_sigma_rad) || !pos(init_min_velocity_sigma) || !pos(init_min_gyro_bias_sigma) ||
      !pos(init_min_accel_bias_sigma))
    return "init_min_*_sigma must be positive";
  return "";
}

// Check() runs in SystemConfig::Check, with the rest of the config.
void MsckfOptions::Load(const ConfigNode& n) { LoadFields(n, this); }

void MsckfOptions::Save(YAML::Node& n) const { SaveFields(*this, n); }

bool MsckfOptions::operator==(const MsckfOptions& o) const { return FieldsEqual(*this, o); }

}  // namespace dkvins::filter
