// Options of IMU preintegration (see preintegration.h).
#pragma once
#include <string>

#include <yaml-cpp/yaml.h>

#include "core/config.h"
#include "core/option_fields.h"

namespace dkvins::imu {

struct ImuPreintegrationOptions {
  // Re-integrate from the raw samples when the bias estimate has moved further than this from
  // the linearization bias (first-order correction is trusted inside this radius).
  double repropagate_gyro_bias_threshold = 0.01;   // rad/s   (norm of the change)
  double repropagate_accel_bias_threshold = 0.1;   // m/s^2   (norm of the change)
  // A gap between consecutive samples longer than this is integrated but reported.
  double max_sample_gap_s = 0.05;
  // Samples whose |gyro| or |accel| exceed these are treated as corrupt and skipped.
  double max_gyro_norm = 50.0;    // rad/s
  double max_accel_norm = 500.0;  // m/s^2

  // The one list of the YAML keys (core/option_fields.h).
  template <class Self, class V>
  static void VisitFields(Self& o, V& v) {
    v("repropagate_gyro_bias_threshold", &o.repropagate_gyro_bias_threshold);
    v("repropagate_accel_bias_threshold", &o.repropagate_accel_bias_threshold);
    v("max_sample_gap_s", &o.max_sample_gap_s);
    v("max_gyro_norm", &o.max_gyro_norm);
    v("max_accel_norm", &o.max_accel_norm);
  }

  std::string Check() const;  // "" when valid
  void Load(const ConfigNode& n);
  void Save(YAML::Node& n) const;
  bool operator==(const ImuPreintegrationOptions& o) const;
};

}  // namespace dkvins::imu
