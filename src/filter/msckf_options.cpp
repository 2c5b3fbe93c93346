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
  if (!pos(static_parallax_px) || !pos(static_max_gyro) || !pos(zero_velocity_sigma) || !pos(zero_motion_sigma_m) ||
      !pos(zero_motion_sigma_rad))
    return "static_parallax_px, static_max_gyro, zero_velocity_sigma, zero_motion_sigma_* must be positive";
  if (init_settle_frames < 1) return "init_settle_frames must be >= 1";
  if (!pos(init_position_sigma_m) || !pos(init_yaw_sigma_rad) || !pos(init_roll_pitch_sigma_rad) ||
      !pos(init_velocity_sigma) || !pos(init_gyro_bias_sigma) || !pos(init_accel_bias_sigma))
    return "init_*_sigma must be positive";
  return "";
}

void MsckfOptions::Load(const ConfigNode& n) {
  n.Get("max_clones", &max_clones);
  n.Get("first_estimate_jacobians", &first_estimate_jacobians);
  n.Get("pixel_sigma", &pixel_sigma);
  n.Get("min_observations", &min_observations);
  n.Get("max_features_per_update", &max_features_per_update);
  n.Get("max_triangulation_rms_px", &max_triangulation_rms_px);
  n.Get("min_triangulation_angle_deg", &min_triangulation_angle_deg);
  n.Get("chi2_probability", &chi2_probability);
  n.Get("zero_velocity_update", &zero_velocity_update);
  n.Get("static_parallax_px", &static_parallax_px);
  n.Get("static_max_gyro", &static_max_gyro);
  n.Get("zero_velocity_sigma", &zero_velocity_sigma);
  n.Get("zero_motion_sigma_m", &zero_motion_sigma_m);
  n.Get("zero_motion_sigma_rad", &zero_motion_sigma_rad);
  n.Get("init_settle_frames", &init_settle_frames);
  n.Get("init_position_sigma_m", &init_position_sigma_m);
  n.Get("init_yaw_sigma_rad", &init_yaw_sigma_rad);
  n.Get("init_roll_pitch_sigma_rad", &init_roll_pitch_sigma_rad);
  n.Get("init_velocity_sigma", &init_velocity_sigma);
  n.Get("init_gyro_bias_sigma", &init_gyro_bias_sigma);
  n.Get("init_accel_bias_sigma", &init_accel_bias_sigma);
  n.CheckNoUnknownKeys();  // Check() runs in SystemConfig::Check, with the rest of the config
}

void MsckfOptions::Save(YAML::Node& n) const {
  n["max_clones"] = max_clones;
  n["first_estimate_jacobians"] = first_estimate_jacobians;
  n["pixel_sigma"] = pixel_sigma;
  n["min_observations"] = min_observations;
  n["max_features_per_update"] = max_features_per_update;
  n["max_triangulation_rms_px"] = max_triangulation_rms_px;
  n["min_triangulation_angle_deg"] = min_triangulation_angle_deg;
  n["chi2_probability"] = chi2_probability;
  n["zero_velocity_update"] = zero_velocity_update;
  n["static_parallax_px"] = static_parallax_px;
  n["static_max_gyro"] = static_max_gyro;
  n["zero_velocity_sigma"] = zero_velocity_sigma;
  n["zero_motion_sigma_m"] = zero_motion_sigma_m;
  n["zero_motion_sigma_rad"] = zero_motion_sigma_rad;
  n["init_settle_frames"] = init_settle_frames;
  n["init_position_sigma_m"] = init_position_sigma_m;
  n["init_yaw_sigma_rad"] = init_yaw_sigma_rad;
  n["init_roll_pitch_sigma_rad"] = init_roll_pitch_sigma_rad;
  n["init_velocity_sigma"] = init_velocity_sigma;
  n["init_gyro_bias_sigma"] = init_gyro_bias_sigma;
  n["init_accel_bias_sigma"] = init_accel_bias_sigma;
}

bool MsckfOptions::operator==(const MsckfOptions& o) const {
  YAML::Node a, b;
  Save(a);
  o.Save(b);
  return ToYamlString(a) == ToYamlString(b);
}

}  // namespace dkvins::filter
