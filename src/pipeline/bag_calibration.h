// Calibration of a rig recorded in a ROS bag (bags carry no calibration), or of an EuRoC folder
// run with --calib instead of its sensor.yaml files (then BagRigDescription describes the folder):
//   --calib DIR   a folder with cam0/sensor.yaml [cam1/sensor.yaml] [imu0/sensor.yaml] (a mav0
//                 folder, or the folder holding mav0/), in the EuRoC format of io/sensor_yaml.h;
//   --calib camchain.yaml [--imu imu.yaml]   Kalibr's files (io/kalibr_yaml.h); their rostopic
//                 keys are the default topics, cam0's timeshift_cam_imu moves the image stamps
//                 onto the IMU clock;
//   --calib calib.json   Basalt's calibration (io/basalt_calib.h), IMU noise included;
//   no --calib    EuRoC's VI-Sensor calibration when the bag is an EuRoC bag (EuRoC's topic
//                 names and 752x480 images), else an error saying what to pass.
#pragma once
#include <string>
#include <vector>

#include "camera/camera.h"
#include "core/measurements.h"
#include "core/time.h"

namespace dkvins::pipeline {

struct RigCalibration {
  std::vector<CameraCalibration> cameras;  // cam0 [, cam1]
  ImuNoise imu_noise;
  Timestamp cam_time_shift_ns = 0;  // t_imu = t_cam + shift (Kalibr timeshift_cam_imu of cam0)
  std::string source;  // what it was read from, for the log
};

struct BagRigDescription {
  std::string bag_path;
  int num_cameras = 1;
  bool has_imu = false;
  bool euroc_topics = false;           // /cam0/image_raw [/cam1/image_raw] [/imu0]
  int image_width = 0, image_height = 0;  // of the first cam0 image
};

// True when --calib names a Kalibr camchain (a .yaml file) rather than a sensor.yaml folder.
bool IsKalibrCamchain(const std::string& calib);
// True when --calib names a Basalt calibration (a .json file).
bool IsBasaltCalibration(const std::string& calib);
// The topics the calibration names (Kalibr rostopic keys: cameras in order, then the IMU's);
// empty when it names none.
std::vector<std::string> CalibrationTopics(const std::string& calib, const std::string& imu_calib);

// Throws ConfigError naming --calib / --imu and the missing file or key.
RigCalibration LoadBagRigCalibration(const std::string& calib, const std::string& imu_calib,
                                     const BagRigDescription& rig);

}  // namespace dkvins::pipeline
