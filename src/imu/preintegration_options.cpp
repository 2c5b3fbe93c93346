#include "imu/preintegration_options.h"

#include <cmath>

namespace dkvins::imu {

std::string ImuPreintegrationOptions::Check() const {
  auto bad = [](double v) { return !std::isfinite(v) || v <= 0.0; };
  if (bad(repropagate_gyro_bias_threshold)) return "repropagate_gyro_bias_threshold must be a positive number";
  if (bad(repropagate_accel_bias_threshold)) return "repropagate_accel_bias_threshold must be a positive number";
  if (bad(max_sample_gap_s)) return "max_sample_gap_s must be a positive number (seconds)";
  if (bad(max_gyro_norm)) return "max_gyro_norm must be a positive number (rad/s)";
  if (bad(max_accel_norm)) return "max_accel_norm must be a positive number (m/s^2)";
  return "";
}

void ImuPreintegrationOptions::Load(const ConfigNode& n) {
  n.Get("repropagate_gyro_bias_threshold", &repropagate_gyro_bias_threshold);
  n.Get("repropagate_accel_bias_threshold", &repropagate_accel_bias_threshold);
  n.Get("max_sample_gap_s", &max_sample_gap_s);
  n.Get("max_gyro_norm", &max_gyro_norm);
  n.Get("max_accel_norm", &max_accel_norm);
  n.CheckNoUnknownKeys();
  const std::string err = Check();
  if (!err.empty()) n.Fail("", err);
}

void ImuPreintegrationOptions::Save(YAML::Node& n) const {
  n["repropagate_gyro_bias_threshold"] = repropagate_gyro_bias_threshold;
  n["repropagate_accel_bias_threshold"] = repropagate_accel_bias_threshold;
  n["max_sample_gap_s"] = max_sample_gap_s;
  n["max_gyro_norm"] = max_gyro_norm;
  n["max_accel_norm"] = max_accel_norm;
}

}  // namespace dkvins::imu
