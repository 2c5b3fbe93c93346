// EuRoC MAV (VI-Sensor) calibration, hard-coded from mav0/cam{0,1}/sensor.yaml and
// mav0/imu0/sensor.yaml: the simulator's sensor rig, and the calibration of a EuRoC bag read
// without one (pipeline/bag_calibration.h).
#pragma once
#include <vector>

#include "camera/camera.h"
#include "core/measurements.h"

namespace dkvins::io {

CameraCalibration EurocCam0();
CameraCalibration EurocCam1();
std::vector<CameraCalibration> EurocStereoRig();  // {cam0, cam1}
ImuNoise EurocImuNoise();                          // ADIS16448

}  // namespace dkvins::io
