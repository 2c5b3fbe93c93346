#include "io/sensor_yaml.h"

#include <cmath>
#include <fstream>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "core/config.h"
#include "core/error.h"

namespace dkvins::io {
namespace {

std::string Num(double v) { return fmt::format("{:.17g}", v); }

std::string List(const std::vector<double>& v) {
  std::string s = "[";
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + Num(v[i]);
  return s + "]";
}

std::string Quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += (c == '\n' || c == '\r') ? ' ' : c;
  }
  return out + "\"";
}

std::string TransformYaml(const SE3& T) {
  const Mat4 M = T.Matrix();
  std::string s = "T_BS:\n  cols: 4\n  rows: 4\n  data: [";
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) s += (c ? ", " : "") + Num(M(r, c));
    if (r < 3) s += ",\n         ";
  }
  return s + "]\n";
}

void CheckSensorType(const ConfigNode& n, const std::string& expected) {
  std::string type;
  if (n.Get("sensor_type", &type) && type != expected)
    n.Fail("sensor_type", fmt::format("expected '{}', got '{}'", expected, type));
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  if (!out) throw DataError(path + ": cannot open file for writing");
  out << text;
  if (!out) throw DataError(path + ": write failed");
}

}  // namespace

SE3 RigidTransformFromRowMajor(const std::vector<double>& data, const std::string& where, double tol) {
  if (data.size() != 16)
    throw ConfigError(fmt::format("{}: expected a 4x4 matrix (16 numbers), got {} numbers", where, data.size()));
  Mat4 M;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) M(r, c) = data[static_cast<size_t>(4 * r + c)];
  if (!M.allFinite()) throw ConfigError(where + ": matrix contains non-finite values");
  if ((M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9)
    throw ConfigError(fmt::format("{}: last row must be 0 0 0 1, got {} {} {} {}", where, M(3, 0), M(3, 1),
                                  M(3, 2), M(3, 3)));
  const Mat3 R = M.topLeftCorner<3, 3>();
  const double ortho_err = (R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff();
  if (ortho_err > tol)
    throw ConfigError(fmt::format("{}: rotation block is not orthonormal (max |R^T R - I| = {:.3g} > {:.3g})", where,
                                  ortho_err, tol));
  if (R.determinant() < 0.0) throw ConfigError(where + ": rotation block has determinant -1 (a reflection)");
  return SE3(so3::Orthonormalize(R), Vec3(M.topRightCorner<3, 1>()));
}

SE3 ReadTransformKey(const ConfigNode& node, const std::string& key) {
  const std::string where = fmt::format("{}: key '{}'", node.file(), node.KeyPath(key));
  const YAML::Node y = node.yaml()[key];
  if (y.IsDefined() && y.IsMap()) {
    for (const char* dim : {"rows", "cols"}) {
      const YAML::Node d = y[dim];
      int v = -1;
      try {
        if (d.IsDefined()) v = d.as<int>();
      } catch (const YAML::Exception&) {
        v = -2;
      }
      if (d.IsDefined() && v != 4) throw ConfigError(fmt::format("{}: '{}' must be 4", where, dim));
    }
  }
  std::vector<double> data;
  node.Require(key, &data);
  return RigidTransformFromRowMajor(data, where);
}

CameraCalibration ReadCameraSensorYaml(const std::string& path) {
  const ConfigNode n = ConfigNode::LoadFile(path);
  CheckSensorType(n, "camera");
  CameraCalibration cal;
  cal.T_B_C = ReadTransformKey(n, "T_BS");
  n.Require("rate_hz", &cal.rate_hz);
  if (!std::isfinite(cal.rate_hz) || cal.rate_hz <= 0.0) n.Fail("rate_hz", "must be a positive number");

  std::string model = "pinhole";
  n.Get("camera_model", &model);
  if (model != "pinhole" && model != "ds" && model != "eucm")
    n.Fail("camera_model", "expected pinhole, ds or eucm, got '" + model + "'");

  CameraIntrinsics k;
  std::vector<int> res;
  n.Require("resolution", &res);
  if (res.size() != 2) n.Fail("resolution", fmt::format("expected [width, height], got {} numbers", res.size()));
  k.width = res[0];
  k.height = res[1];
  std::vector<double> intr;
  n.Require("intrinsics", &intr);
  if (intr.size() != 4) n.Fail("intrinsics", fmt::format("expected [fu, fv, cu, cv], got {} numbers", intr.size()));
  k.fx = intr[0];
  k.fy = intr[1];
  k.cx = intr[2];
  k.cy = intr[3];
  std::string dist = "none";
  n.Get("distortion_model", &dist);
  try {
    k.distortion = ParseDistortionModel(dist);
  } catch (const ConfigError& e) {
    n.Fail("distortion_model", e.what());
  }
  k.coeffs.clear();
  n.Get("distortion_coefficients", &k.coeffs);
  if (k.distortion == DistortionModel::kNone) {
    for (double c : k.coeffs)
      if (c != 0.0) n.Fail("distortion_coefficients", "must be empty or zero for distortion_model none");
    k.coeffs.clear();
  }
  if (model != CameraModelName(k.distortion))
    n.Fail("camera_model", fmt::format("'{}' does not go with distortion_model {} (expected camera_model {})", model,
                                       ToString(k.distortion), CameraModelName(k.distortion)));
  if (k.distortion != DistortionModel::kNone && k.coeffs.size() != DistortionCoefficientCount(k.distortion)) {
    n.Fail("distortion_coefficients", fmt::format("{} needs {} coefficients, got {}", ToString(k.distortion),
                                                  DistortionCoefficientCount(k.distortion), k.coeffs.size()));
  }
  const std::string err = k.Check();
  if (!err.empty()) n.Fail("intrinsics", err);
  cal.camera = Camera(k);
  n.Get("line_delay_s", &cal.line_delay_s);
  // The whole readout (height rows) must fit in one frame period.
  if (!std::isfinite(cal.line_delay_s) || cal.line_delay_s < 0.0 || cal.line_delay_s * k.height >= 1.0 / cal.rate_hz)
    n.Fail("line_delay_s", fmt::format("must be >= 0 s with the readout ({} rows) shorter than a frame at {} Hz, got {}",
                                       k.height, cal.rate_hz, cal.line_delay_s));
  return cal;
}

ImuCalibration ReadImuSensorYaml(const std::string& path) {
  const ConfigNode n = ConfigNode::LoadFile(path);
  CheckSensorType(n, "imu");
  ImuCalibration cal;
  cal.T_B_I = ReadTransformKey(n, "T_BS");
  ImuNoise& z = cal.noise;
  n.Require("rate_hz", &z.rate_hz);
  n.Require("gyroscope_noise_density", &z.gyro_noise_density);
  n.Require("gyroscope_random_walk", &z.gyro_random_walk);
  n.Require("accelerometer_noise_density", &z.accel_noise_density);
  n.Require("accelerometer_random_walk", &z.accel_random_walk);
  const std::string err = z.Check();
  if (!err.empty()) {
    // name the offending key: ImuNoise::Check() starts its message with it
    const std::string key = err.substr(0, err.find(' '));
    n.Fail(key, err);
  }
  return cal;
}

std::string CameraSensorYamlString(const CameraCalibration& cal, const std::string& comment) {
  const CameraIntrinsics& k = cal.camera.intrinsics();
  std::string s = "%YAML:1.0\n# General sensor definitions.\nsensor_type: camera\n";
  s += "comment: " + Quoted(comment.empty() ? "written by dkvins" : comment) + "\n\n";
  s += "# Sensor extrinsics wrt. the body-frame.\n" + TransformYaml(cal.T_B_C) + "\n";
  s += "# Camera specific definitions.\n";
  s += "rate_hz: " + Num(cal.rate_hz) + "\n";
  s += fmt::format("resolution: [{}, {}]\n", k.width, k.height);
  s += "camera_model: " + CameraModelName(k.distortion) + "\n";
  s += "intrinsics: " + List({k.fx, k.fy, k.cx, k.cy}) + " #fu, fv, cu, cv\n";
  s += "distortion_model: " + ToString(k.distortion) + "\n";
  s += "distortion_coefficients: " + List(k.coeffs) + "\n";
  if (cal.rolling_shutter()) s += "line_delay_s: " + Num(cal.line_delay_s) + "  # rolling shutter, row to row\n";
  return s;
}

std::string ImuSensorYamlString(const ImuCalibration& cal, const std::string& comment) {
  const ImuNoise& z = cal.noise;
  std::string s = "%YAML:1.0\nsensor_type: imu\n";
  s += "comment: " + Quoted(comment.empty() ? "written by dkvins" : comment) + "\n\n";
  s += "# Sensor extrinsics wrt. the body-frame.\n" + TransformYaml(cal.T_B_I);
  s += "rate_hz: " + Num(z.rate_hz) + "\n\n";
  s += "# inertial sensor noise model parameters (static)\n";
  s += "gyroscope_noise_density: " + Num(z.gyro_noise_density) + "     # [ rad / s / sqrt(Hz) ]\n";
  s += "gyroscope_random_walk: " + Num(z.gyro_random_walk) + "       # [ rad / s^2 / sqrt(Hz) ]\n";
  s += "accelerometer_noise_density: " + Num(z.accel_noise_density) + "  # [ m / s^2 / sqrt(Hz) ]\n";
  s += "accelerometer_random_walk: " + Num(z.accel_random_walk) + "    # [ m / s^3 / sqrt(Hz) ]\n";
  return s;
}

void WriteCameraSensorYaml(const std::string& path, const CameraCalibration& cal, const std::string& comment) {
  WriteText(path, CameraSensorYamlString(cal, comment));
}

void WriteImuSensorYaml(const std::string& path, const ImuCalibration& cal, const std::string& comment) {
  WriteText(path, ImuSensorYamlString(cal, comment));
}

}  // namespace dkvins::io
