// Basalt's calibration JSON (calib.json, as in basalt's data/ folder; cereal layout, everything
// under "value0"):
//   T_imu_cam   [{px, py, pz, qx, qy, qz, qw}] per camera: camera -> IMU, i.e. dkvins's T_B_C
//   intrinsics  [{camera_type, intrinsics: {...}}]: "ds" (fx fy cx cy xi alpha), "eucm"
//               (fx fy cx cy alpha beta), "ucm" (fx fy cx cy alpha: eucm with beta 1), "kb4"
//               (fx fy cx cy k1..k4: equidistant), "pinhole" (fx fy cx cy), "pinhole-radtan8"
//               (k1 k2 p1 p2 k3 k4 k5 k6 rpmax: read when k3..k6 are 0, as radtan); "fov" refused
//   resolution  [[w, h]] per camera
//   imu_update_rate, accel_noise_std, gyro_noise_std, accel_bias_std, gyro_bias_std (3 each):
//               continuous-time noise densities and random walks, as Kalibr's imu.yaml
//   cam_time_offset_ns (optional): t_imu = t_cam + offset, as Kalibr's timeshift_cam_imu
// Other keys (vignette, calib_*_bias, mocap) are not used. Errors are ConfigError
// "file: key 'value0.intrinsics[1].intrinsics.xi': reason".
#pragma once
#include <string>
#include <vector>

#include "camera/camera.h"
#include "core/measurements.h"
#include "core/time.h"

namespace dkvins::io {

struct BasaltCalibration {
  std::vector<CameraCalibration> cameras;
  ImuNoise imu_noise;  // rate_hz from imu_update_rate
  Timestamp cam_time_offset_ns = 0;
};

BasaltCalibration ReadBasaltCalibration(const std::string& path);  // throws ConfigError

}  // namespace dkvins::io
