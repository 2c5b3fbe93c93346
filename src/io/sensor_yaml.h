// EuRoC / Kalibr-style per-sensor calibration files (mav0/<sensor>/sensor.yaml).
//
// Camera:  T_BS {rows: 4, cols: 4, data: [16 row-major]} (sensor -> body, i.e. T_B_C),
//          rate_hz, resolution [w, h], camera_model: pinhole | ds | eucm, intrinsics [fu, fv, cu, cv],
//          distortion_model (radial-tangential | equidistant | none; double-sphere with camera_model ds,
//          extended-unified with eucm), distortion_coefficients (radtan: k1 k2 p1 p2, equidistant:
//          k1..k4, double-sphere: xi alpha, extended-unified: alpha beta), optional line_delay_s
//          (rolling shutter: seconds between consecutive rows, default 0 = global shutter; the
//          stamp is the centre row's time, see CameraCalibration in camera/camera.h).
// IMU:     T_BS (T_B_I), rate_hz, gyroscope_noise_density, gyroscope_random_walk,
//          accelerometer_noise_density, accelerometer_random_walk.
// Files start with "%YAML:1.0" (OpenCV FileStorage header). Errors are ConfigError
// "file: key 'k': reason".
#pragma once
#include <string>
#include <vector>

#include "camera/camera.h"
#include "core/lie.h"
#include "core/measurements.h"

namespace dkvins {
class ConfigNode;
}  // namespace dkvins

namespace dkvins::io {

struct ImuCalibration {
  ImuNoise noise;  // noise densities + rate_hz
  SE3 T_B_I;       // IMU -> body (identity for EuRoC)
};

// A 4x4 row-major matrix (16 numbers) as a rigid transform. The rotation block must be
// orthonormal with det +1 within `tol` (|R^T R - I|_max), the last row 0 0 0 1; the rotation is
// re-orthonormalized. `where` prefixes the error message (e.g. "file: key 'T_BS'").
SE3 RigidTransformFromRowMajor(const std::vector<double>& data, const std::string& where, double tol = 1e-4);

// Reads the T_BS key of a sensor.yaml node (OpenCV matrix map or a flat list of 16).
SE3 ReadTransformKey(const ConfigNode& node, const std::string& key);

CameraCalibration ReadCameraSensorYaml(const std::string& path);  // throws ConfigError
ImuCalibration ReadImuSensorYaml(const std::string& path);         // throws ConfigError

// Writers produce the same format the readers accept (full double precision).
std::string CameraSensorYamlString(const CameraCalibration& cal, const std::string& comment = "");
std::string ImuSensorYamlString(const ImuCalibration& cal, const std::string& comment = "");
void WriteCameraSensorYaml(const std::string& path, const CameraCalibration& cal,
                           const std::string& comment = "");  // throws DataError if unwritable
void WriteImuSensorYaml(const std::string& path, const ImuCalibration& cal, const std::string& comment = "");

}  // namespace dkvins::io
