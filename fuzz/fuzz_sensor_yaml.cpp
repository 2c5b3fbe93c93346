// sensor.yaml readers (camera, IMU) on arbitrary text: a calibration or a ConfigError.
#include <cmath>
#include <cstddef>
#include <cstdint>

#include <yaml-cpp/yaml.h>

#include "core/error.h"
#include "fuzz_files.h"
#include "io/sensor_yaml.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  static const std::string path = dkvins::fuzz::ScratchPath("sensor.yaml");
  dkvins::fuzz::WriteFile(path, data, size);
  try {
    const dkvins::CameraCalibration c = dkvins::io::ReadCameraSensorYaml(path);
    if (!c.T_B_C.t().allFinite() || !(c.rate_hz > 0)) __builtin_trap();
  } catch (const dkvins::Error&) {
  }
#if DKVINS_FUZZ_TOLERATE_KNOWN
  catch (const YAML::Exception&) {  // triage only, see fuzz/CMakeLists.txt
  }
#endif
  try {
    const dkvins::io::ImuCalibration c = dkvins::io::ReadImuSensorYaml(path);
    if (!c.T_B_I.t().allFinite() || !(c.noise.rate_hz > 0)) __builtin_trap();
  } catch (const dkvins::Error&) {
  }
#if DKVINS_FUZZ_TOLERATE_KNOWN
  catch (const YAML::Exception&) {  // triage only, see fuzz/CMakeLists.txt
  }
#endif
  return 0;
}
