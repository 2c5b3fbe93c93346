// Kalibr calibration files (https://github.com/ethz-asl/kalibr/wiki/yaml-formats):
//   camchain.yaml  camN: {camera_model: pinhole | ds | eucm, intrinsics [fu, fv, pu, pv] (ds:
//                  [xi, alpha, fu, fv, pu, pv], eucm: [alpha, beta, fu, fv, pu, pv]), resolution [w, h],
//                  distortion_model radtan | equidistant | none (ds, eucm: none), distortion_coeffs,
//                  T_cam_imu (4x4 rows: IMU -> camera, p_C = T_cam_imu p_I), T_cn_cnm1 (camera
//                  n-1 -> camera n), timeshift_cam_imu (s: t_imu = t_cam + shift), rostopic}
//   imu.yaml       imu0: {accelerometer_noise_density, accelerometer_random_walk,
//                  gyroscope_noise_density, gyroscope_random_walk, update_rate, rostopic}, or
//                  those keys at the top level (Kalibr's input format, TUM-VI's dso/imu_config.yaml)
// dkvins's body frame is the IMU, so T_B_C = T_cam_imu^-1; a camera without T_cam_imu gets it
// from T_cn_cnm1 and the camera before. Kalibr's pinhole-radtan, pinhole-equi, ds-none and
// eucm-none are read; omni and fov are refused by name. Errors are ConfigError
// "file: key 'camN.k': reason".
#pragma once
#include <string>
#include <vector>

#include "camera/camera.h"
#include "core/measurements.h"

namespace dkvins::io {

struct KalibrCamera {
  CameraCalibration calibration;
  double timeshift_cam_imu_s = 0;  // t_imu = t_cam + shift
  std::string rostopic;            // "" when absent
};

std::vector<KalibrCamera> ReadKalibrCamchain(const std::string& path);

struct KalibrImu {
  ImuNoise noise;
  std::string rostopic;
};

KalibrImu ReadKalibrImu(const std::string& path);

}  // namespace dkvins::io
