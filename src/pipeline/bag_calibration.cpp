#include "pipeline/bag_calibration.h"

#include <filesystem>

#include <fmt/format.h>

#include "core/error.h"
#include "io/basalt_calib.h"
#include "io/kalibr_yaml.h"
#include "io/sensor_yaml.h"
#include "io/euroc_calibration.h"

namespace dkvins::pipeline {

namespace fs = std::filesystem;

namespace {
RigCalibration FromSensorYamlFolder(const std::string& calib, const BagRigDescription& rig) {
  fs::path dir = fs::path(calib);
  if (fs::is_directory(dir / "mav0")) dir /= "mav0";
  RigCalibration cal;
  cal.source = dir.string();
  for (int c = 0; c < rig.num_cameras; ++c) {
    const fs::path yaml = dir / ("cam" + std::to_string(c)) / "sensor.yaml";
    if (!fs::is_regular_file(yaml))
      throw ConfigError(fmt::format("--calib {}: no {} (the bag's camera {} needs it)", calib, yaml.string(), c));
    cal.cameras.push_back(io::ReadCameraSensorYaml(yaml.string()));
  }
  if (rig.has_imu) {
    const fs::path yaml = dir / "imu0" / "sensor.yaml";
    if (!fs::is_regular_file(yaml))
      throw ConfigError(fmt::format("--calib {}: no {} (the bag has an IMU topic)", calib, yaml.string()));
    cal.imu_noise = io::ReadImuSensorYaml(yaml.string()).noise;
  }
  return cal;
}
RigCalibration FromBasalt(const std::string& json, const BagRigDescription& rig) {
  const io::BasaltCalibration b = io::ReadBasaltCalibration(json);
  if (static_cast<int>(b.cameras.size()) < rig.num_cameras)
    throw ConfigError(fmt::format("--calib {}: {} camera(s), the data needs {}", json, b.cameras.size(), rig.num_cameras));
  RigCalibration cal;
  cal.cameras.assign(b.cameras.begin(), b.cameras.begin() + rig.num_cameras);
  cal.imu_noise = b.imu_noise;
  cal.cam_time_shift_ns = b.cam_time_offset_ns;
  cal.source = "Basalt " + json;
  return cal;
}

RigCalibration FromKalibr(const std::string& camchain, const std::string& imu_yaml, const BagRigDescription& rig) {
  const std::vector<io::KalibrCamera> cams = io::ReadKalibrCamchain(camchain);
  if (static_cast<int>(cams.size()) < rig.num_cameras)
    throw ConfigError(fmt::format("--calib {}: {} camera(s), the bag's topics need {}", camchain, cams.size(),
                                  rig.num_cameras));
  RigCalibration cal;
  for (int c = 0; c < rig.num_cameras; ++c) cal.cameras.push_back(cams[static_cast<size_t>(c)].calibration);
  cal.cam_time_shift_ns = FromSeconds(cams[0].timeshift_cam_imu_s);
  cal.source = "Kalibr " + camchain;
  if (rig.has_imu) {
    if (imu_yaml.empty())
      throw ConfigError("--calib " + camchain + " is a Kalibr camchain: the IMU's noise needs --imu imu.yaml as well");
    if (!fs::is_regular_file(imu_yaml)) throw ConfigError("--imu " + imu_yaml + ": not found");
    cal.imu_noise = io::ReadKalibrImu(imu_yaml).noise;
    cal.source += " + " + imu_yaml;
  }
  return cal;
}
}  // namespace

bool IsBasaltCalibration(const std::string& calib) {
  return fs::path(calib).extension() == ".json" && !fs::is_directory(calib);
}

bool IsKalibrCamchain(const std::string& calib) {
  const std::string ext = fs::path(calib).extension().string();
  return !calib.empty() && (ext == ".yaml" || ext == ".yml") && !fs::is_directory(calib);
}

std::vector<std::string> CalibrationTopics(const std::string& calib, const std::string& imu_calib) {
  std::vector<std::string> topics;
  if (!IsKalibrCamchain(calib) || !fs::is_regular_file(calib)) return topics;
  for (const io::KalibrCamera& c : io::ReadKalibrCamchain(calib)) {
    if (c.rostopic.empty()) return {};
    topics.push_back(c.rostopic);
  }
  if (!imu_calib.empty() && fs::is_regular_file(imu_calib)) {
    const std::string t = io::ReadKalibrImu(imu_calib).rostopic;
    if (!t.empty()) topics.push_back(t);
  }
  return topics;
}

RigCalibration LoadBagRigCalibration(const std::string& calib, const std::string& imu_calib,
                                     const BagRigDescription& rig) {
  if (!imu_calib.empty() && !IsKalibrCamchain(calib))
    throw ConfigError("--imu " + imu_calib + ": only with a Kalibr --calib camchain.yaml");
  if (!calib.empty()) {
    if (!fs::exists(calib)) throw ConfigError("--calib " + calib + ": not found");
    if (IsKalibrCamchain(calib)) return FromKalibr(calib, imu_calib, rig);
    if (IsBasaltCalibration(calib)) return FromBasalt(calib, rig);
    if (!fs::is_directory(calib))
      throw ConfigError("--calib " + calib +
                        ": expected a Kalibr camchain.yaml, a Basalt calib.json or a folder with cam0/sensor.yaml, cam1/sensor.yaml and "
                        "imu0/sensor.yaml (EuRoC format, see README 'Your own camera')");
    return FromSensorYamlFolder(calib, rig);
  }
  const bool euroc_images = rig.image_width == 752 && rig.image_height == 480;
  if (rig.euroc_topics && euroc_images) {
    RigCalibration cal;
    cal.cameras = {io::EurocCam0()};
    if (rig.num_cameras > 1) cal.cameras.push_back(io::EurocCam1());
    cal.imu_noise = io::EurocImuNoise();
    cal.source = "EuRoC's VI-Sensor calibration (EuRoC topics and 752x480 images, no --calib)";
    return cal;
  }
  throw ConfigError(fmt::format(
      "{}: bags carry no calibration and this is not an EuRoC bag ({}, {}x{} images): pass --calib DIR, a folder "
      "with cam0/sensor.yaml{}{} (EuRoC format, README 'Your own camera'), or Kalibr's --calib camchain.yaml "
      "--imu imu.yaml",
      rig.bag_path, rig.euroc_topics ? "EuRoC topics" : "not EuRoC's topic names", rig.image_width, rig.image_height,
      rig.num_cameras > 1 ? ", cam1/sensor.yaml" : "", rig.has_imu ? ", imu0/sensor.yaml" : ""));
}

}  // namespace dkvins::pipeline
