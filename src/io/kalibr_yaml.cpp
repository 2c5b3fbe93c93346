#include "io/kalibr_yaml.h"

#include <cmath>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "core/config.h"
#include "core/error.h"
#include "io/sensor_yaml.h"

namespace dkvins::io {

namespace {

// A 4x4 matrix written as four rows of four numbers, as a rigid transform.
SE3 ReadRowsTransform(const ConfigNode& n, const std::string& key) {
  const YAML::Node m = n.yaml()[key];
  n.Ignore(key);
  std::vector<double> data;
  if (m.IsSequence() && m.size() == 4) {
    for (const auto& row : m) {
      if (!row.IsSequence() || row.size() != 4) break;
      for (const auto& v : row) {
        try {
          data.push_back(v.as<double>());
        } catch (const YAML::Exception&) {
          n.Fail(key, "expected numbers, got '" + (v.IsScalar() ? v.Scalar() : std::string("a list or map")) + "'");
        }
      }
    }
  }
  if (data.size() != 16) n.Fail(key, "expected 4 rows of 4 numbers (a 4x4 transform)");
  return RigidTransformFromRowMajor(data, n.file() + ": key '" + n.KeyPath(key) + "'");
}

// Kalibr's camera models (camera_model + distortion_model, its "pinhole-radtan", "ds-none", ...):
// pinhole with radtan / equidistant (also "equi") / none; ds and eucm with distortion none and
// their two parameters first in `intrinsics` ([xi, alpha, fu, fv, pu, pv], [alpha, beta, ...]).
CameraIntrinsics ReadIntrinsics(const ConfigNode& c) {
  std::string model = "pinhole";
  c.Get("camera_model", &model);
  const bool unified = model == "ds" || model == "eucm";
  if (model == "omni")
    c.Fail("camera_model",
           "'omni' (unified model + radtan, Kalibr's omni-radtan) is not supported: calibrate with ds-none or "
           "eucm-none (double sphere / extended unified, the same lenses) or pinhole-equi");
  if (model != "pinhole" && !unified)
    c.Fail("camera_model", "'" + model + "' is not supported yet (pinhole, ds, eucm)");
  CameraIntrinsics k;
  std::vector<int> res;
  c.Require("resolution", &res);
  if (res.size() != 2) c.Fail("resolution", fmt::format("expected [width, height], got {} numbers", res.size()));
  k.width = res[0];
  k.height = res[1];
  std::vector<double> in;
  c.Require("intrinsics", &in);
  const size_t num_intrinsics = unified ? 6 : 4;
  if (in.size() != num_intrinsics)
    c.Fail("intrinsics", fmt::format("camera_model {} expects {}, got {} numbers", model,
                                     model == "ds"     ? "[xi, alpha, fu, fv, pu, pv]"
                                     : model == "eucm" ? "[alpha, beta, fu, fv, pu, pv]"
                                                       : "[fu, fv, pu, pv]",
                                     in.size()));
  const size_t f = num_intrinsics - 4;  // index of fu
  k.fx = in[f];
  k.fy = in[f + 1];
  k.cx = in[f + 2];
  k.cy = in[f + 3];
  std::string dist;
  c.Require("distortion_model", &dist);
  c.Require("distortion_coeffs", &k.coeffs);
  if (unified) {
    if (dist != "none" || !k.coeffs.empty())
      c.Fail("distortion_model", "camera_model " + model + " takes distortion_model none and no distortion_coeffs, got '" +
                                     dist + "'");
    k.distortion = model == "ds" ? DistortionModel::kDoubleSphere : DistortionModel::kExtendedUnified;
    k.coeffs = {in[0], in[1]};
  } else if (dist == "radtan") {
    k.distortion = DistortionModel::kRadialTangential;
  } else if (dist == "equidistant" || dist == "equi") {
    k.distortion = DistortionModel::kEquidistant;
  } else if (dist == "none") {
    k.distortion = DistortionModel::kNone;
    k.coeffs.clear();
  } else {
    c.Fail("distortion_model", "'" + dist + "' is not supported yet (radtan, equidistant, none)");
  }
  if (k.coeffs.size() != DistortionCoefficientCount(k.distortion))
    c.Fail("distortion_coeffs", fmt::format("{} needs {} coefficients, got {}", dist,
                                            DistortionCoefficientCount(k.distortion), k.coeffs.size()));
  if (const std::string err = k.Check(); !err.empty()) c.Fail("intrinsics", err);
  return k;
}

// T_cam_imu of camera n from T_cn_cnm1 and camera n-1 when it has none; checks them when both.
SE3 CameraFromImu(const ConfigNode& c, const std::vector<KalibrCamera>& before) {
  const bool has_imu = c.Has("T_cam_imu"), has_chain = c.Has("T_cn_cnm1") && !before.empty();
  if (!has_imu && !has_chain) c.Fail("T_cam_imu", "missing (and no T_cn_cnm1 to the camera before)");
  if (!has_chain) return ReadRowsTransform(c, "T_cam_imu");
  const SE3 T_prev_imu = before.back().calibration.T_B_C.Inverse();
  const SE3 chained = ReadRowsTransform(c, "T_cn_cnm1") * T_prev_imu;
  if (!has_imu) return chained;
  const SE3 direct = ReadRowsTransform(c, "T_cam_imu");
  const SE3 d = direct.Inverse() * chained;
  const double angle = 2 * std::acos(std::min(1.0, std::abs(d.so3().w())));
  if (angle > 1e-3 || d.t().norm() > 1e-3)
    c.Fail("T_cn_cnm1", fmt::format("disagrees with T_cam_imu of this and the previous camera by {:.3g} rad, {:.3g} m",
                                    angle, d.t().norm()));
  return direct;
}

}  // namespace

std::vector<KalibrCamera> ReadKalibrCamchain(const std::string& path) {
  const ConfigNode root = ConfigNode::LoadFile(path);
  std::vector<KalibrCamera> cams;
  for (int i = 0; root.Has("cam" + std::to_string(i)); ++i) {
    const ConfigNode c = root.Child("cam" + std::to_string(i));
    KalibrCamera kc;
    kc.calibration.camera = Camera(ReadIntrinsics(c));
    kc.calibration.T_B_C = CameraFromImu(c, cams).Inverse();
    c.Get("timeshift_cam_imu", &kc.timeshift_cam_imu_s);
    if (!std::isfinite(kc.timeshift_cam_imu_s) || std::abs(kc.timeshift_cam_imu_s) > 1.0)
      c.Fail("timeshift_cam_imu", fmt::format("{} s is implausible (|shift| <= 1 s)", kc.timeshift_cam_imu_s));
    c.Get("rostopic", &kc.rostopic);
    c.Ignore("cam_overlaps");
    c.CheckNoUnknownKeys();
    cams.push_back(std::move(kc));
  }
  if (cams.empty()) throw ConfigError(path + ": no cam0 (expected a Kalibr camchain.yaml)");
  root.CheckNoUnknownKeys();
  return cams;
}

KalibrImu ReadKalibrImu(const std::string& path) {
  const ConfigNode root = ConfigNode::LoadFile(path);
  // Kalibr writes imu0: {...}; its input files (and TUM-VI's dso/imu_config.yaml) hold the keys at the top.
  const bool top_level = !root.Has("imu0") && root.Has("accelerometer_noise_density");
  if (!root.Has("imu0") && !top_level) throw ConfigError(path + ": no imu0 (expected a Kalibr imu.yaml)");
  const ConfigNode n = top_level ? root : root.Child("imu0");
  KalibrImu imu;
  ImuNoise& z = imu.noise;
  n.Require("accelerometer_noise_density", &z.accel_noise_density);
  n.Require("accelerometer_random_walk", &z.accel_random_walk);
  n.Require("gyroscope_noise_density", &z.gyro_noise_density);
  n.Require("gyroscope_random_walk", &z.gyro_random_walk);
  n.Require("update_rate", &z.rate_hz);
  n.Get("rostopic", &imu.rostopic);
  for (const char* k : {"model", "time_offset", "T_i_b"}) n.Ignore(k);  // body = IMU in dkvins
  n.CheckNoUnknownKeys();
  if (const std::string err = z.Check(); !err.empty()) throw ConfigError(path + (top_level ? ": " : ": imu0: ") + err);
  return imu;
}

}  // namespace dkvins::io
