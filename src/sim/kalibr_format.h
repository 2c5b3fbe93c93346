// Writers for Kalibr's calibration files (the layouts TUM-VI and UZH-FPV ship; read back by
// io/kalibr_yaml.h): camchain.yaml (camN: camera_model, intrinsics, distortion, resolution,
// T_cam_imu = T_B_C^-1 since the body is the IMU, T_cn_cnm1 for N > 0, timeshift_cam_imu,
// rostopic) and the IMU's noise with the keys at the top level (Kalibr's input imu.yaml, TUM-VI's
// dso/imu_config.yaml) or under imu0 (what Kalibr writes). Numbers with 17 significant digits.
// Throw DataError naming the file when it cannot be written.
#pragma once
#include <string>
#include <vector>

#include "camera/camera.h"
#include "core/measurements.h"

namespace dkvins::sim {

void WriteKalibrCamchain(const std::string& path, const std::vector<CameraCalibration>& cams, const std::string& comment);
void WriteKalibrImu(const std::string& path, const ImuNoise& noise, bool under_imu0, const std::string& comment);

}  // namespace dkvins::sim
