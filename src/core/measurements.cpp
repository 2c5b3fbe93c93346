#include "core/measurements.h"

#include <cmath>

namespace dkvins {

std::string ImuNoise::Check() const {
  auto bad = [](double v) { return !std::isfinite(v) || v <= 0.0; };
  if (bad(gyro_noise_density)) return "gyroscope_noise_density must be a positive number";
  if (bad(gyro_random_walk)) return "gyroscope_random_walk must be a positive number";
  if (bad(accel_noise_density)) return "accelerometer_noise_density must be a positive number";
  if (bad(accel_random_walk)) return "accelerometer_random_walk must be a positive number";
  if (bad(rate_hz)) return "rate_hz must be a positive number";
  return "";
}

}  // namespace dkvins
