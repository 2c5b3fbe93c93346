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
  LoadFields(n, this);
  const std::string err = Check();
  if (!err.empty()) n.Fail("", err);
}

void ImuPreintegrationOptions::Save(YAML::Node& n) const { SaveFields(*this, n); }

bool ImuPreintegrationOptions::operator==(const ImuPreintegrationOptions& o) const { return FieldsEqual(*this, o); }

}  // namespace dkvins::imu
