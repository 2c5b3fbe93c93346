#include "sim/sim_options.h"

#include <cmath>

#include "core/error.h"

namespace dkvins::sim {

TrajectoryKind ParseTrajectoryKind(const std::string& name) {
  if (name == "easy") return TrajectoryKind::kEasy;
  if (name == "aggressive") return TrajectoryKind::kAggressive;
  if (name == "loop") return TrajectoryKind::kLoop;
  throw ConfigError("unknown trajectory '" + name + "' (expected easy, aggressive or loop)");
}

std::string ToString(TrajectoryKind kind) {
  switch (kind) {
    case TrajectoryKind::kEasy: return "easy";
    case TrajectoryKind::kAggressive: return "aggressive";
    case TrajectoryKind::kLoop: return "loop";
  }
  return "?";
}

SceneKind ParseSceneKind(const std::string& name) {
  if (name == "room") return SceneKind::kRoom;
  if (name == "low_texture") return SceneKind::kLowTexture;
  throw ConfigError("unknown scene '" + name + "' (expected room or low_texture)");
}

std::string ToString(SceneKind kind) {
  switch (kind) {
    case SceneKind::kRoom: return "room";
    case SceneKind::kLowTexture: return "low_texture";
  }
  return "?";
}

void SimOptions::DisableNoise() {
  imu_noise = false;
  imu_bias = false;
  image_noise_sigma = 0.0;
  pixel_noise_sigma = 0.0;
  outlier_fraction = 0.0;
}

std::string SimOptions::Check() const {
  auto finite_pos = [](double v) { return std::isfinite(v) && v > 0.0; };
  auto finite_nonneg = [](double v) { return std::isfinite(v) && v >= 0.0; };
  if (!finite_pos(duration_s) || duration_s > 3600.0) return "duration must be in (0, 3600] s";
  if (!finite_nonneg(static_s) || !finite_nonneg(blend_s)) return "static_s and blend_s must be >= 0";
  if (static_s + blend_s >= duration_s) return "duration must be longer than static_s + blend_s";
  if (start_time < 0) return "start_time must be >= 0";
  if (!finite_pos(imu_rate_hz) || imu_rate_hz > 10000.0) return "imu_rate_hz must be in (0, 10000]";
  if (!finite_pos(camera_rate_hz) || camera_rate_hz > imu_rate_hz)
    return "camera_rate_hz must be in (0, imu_rate_hz]";
  if (const std::string e = imu_noise_model.Check(); !e.empty()) return "imu noise: " + e;
  if (!finite_nonneg(initial_gyro_bias_sigma) || !finite_nonneg(initial_accel_bias_sigma))
    return "initial bias sigmas must be >= 0";
  if (!finite_nonneg(image_noise_sigma)) return "image_noise_sigma must be >= 0";
  if (!finite_nonneg(blur_exposure_ms) || blur_exposure_ms >= 1000.0 / camera_rate_hz)
    return "blur exposure must be >= 0 and shorter than the frame period";
  if (blur_samples < 0 || blur_samples > 64) return "blur_samples must be in [0 (auto), 64]";
  if (!std::isfinite(low_light_gain) || low_light_gain <= 0.0 || low_light_gain > 1.0)
    return "low_light_gain must be in (0, 1]";
  if (png_compression < 0 || png_compression > 9) return "png_compression must be in [0, 9]";
  if (threads < 1 || threads > 64) return "threads must be in [1, 64]";
  if (!finite_pos(texel_size_m) || texel_size_m < 0.001) return "texel_size_m must be >= 0.001 m";
  if (num_landmarks < 1 || num_landmarks > 1000000) return "num_landmarks must be in [1, 1e6]";
  if (!finite_nonneg(pixel_noise_sigma)) return "pixel_noise_sigma must be >= 0";
  if (!std::isfinite(outlier_fraction) || outlier_fraction < 0.0 || outlier_fraction > 1.0)
    return "outlier_fraction must be in [0, 1]";
  if (!std::isfinite(cam_time_shift_ms) || std::abs(cam_time_shift_ms) >= 1000.0)
    return "cam_time_shift_ms must be a finite shift below 1000 ms";
  if (!finite_nonneg(line_delay_us) || line_delay_us >= 1000.0)
    return "line_delay_us must be in [0, 1000) us (the readout must also fit a frame: sim/rolling_shutter.h)";
  return "";
}

}  // namespace dkvins::sim
