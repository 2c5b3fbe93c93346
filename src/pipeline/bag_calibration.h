// Calibration of a rig recorded in a ROS bag (bags carry no calibration):
//   --calib DIR   a folder with cam0/sensor.yaml [cam1/sensor.yaml] [imu0/sensor.yaml] (a mav0
//                 folder, or the folder holding mav0/), in the EuRoC format of io/sensor_yaml.h;
//   no --calib    EuRoC's VI-Sensor calibration when the bag is an EuRoC bag (EuRoC's topic
//                 names and 752x480 images), else an error saying what to pass.
#pragma once
#include <string>
#include <vector>

#include "camera/camera.h"
#include "core/measurements.h"

namespace dkvins::pipeline {

struct RigCalibration {
  std::vector<CameraCalibration> cameras;  // cam0 [, cam1]
  ImuNoise imu_noise;
  std::string source;  // what it was read from, for the log
};

struct BagRigDescription {
  std::string bag_path;
  int num_cameras = 1;
  bool has_imu = false;
  bool euroc_topics = false;           // /cam0/image_raw [/cam1/image_raw] [/imu0]
  int image_width = 0, image_height = 0;  // of the first cam0 image
};

// Throws ConfigError naming --calib and the missing file or key.
RigCalibration LoadBagRigCalibration(const std::string& calib, const BagRigDescription& rig);

}  // namespace dkvins::pipeline
