#include "io/basalt_calib.h"

#include <cmath>
#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/error.h"

namespace dkvins::io {
namespace {

using Json = nlohmann::json;

// Reads values out of one JSON object and names file and key path in every error.
class JsonReader {
 public:
  JsonReader(const std::string& file, const Json& j, std::string path) : file_(file), j_(j), path_(std::move(path)) {}

  [[noreturn]] void Fail(const std::string& key, const std::string& why) const {
    throw ConfigError(fmt::format("{}: key '{}': {}", file_, Key(key), why));
  }
  std::string Key(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  const Json& At(const std::string& key) const {
    if (!j_.is_object() || !j_.contains(key)) Fail(key, "missing");
    return j_.at(key);
  }
  bool Has(const std::string& key) const { return j_.is_object() && j_.contains(key); }
  double Number(const std::string& key) const {
    const Json& v = At(key);
    if (!v.is_number() || !std::isfinite(v.get<double>())) Fail(key, "expected a number, got " + v.dump());
    return v.get<double>();
  }
  std::string String(const std::string& key) const {
    const Json& v = At(key);
    if (!v.is_string()) Fail(key, "expected a string, got " + v.dump());
    return v.get<std::string>();
  }
  // A list of three equal-kind numbers (noise per axis): their first, checked to be all equal.
  double Isotropic(const std::string& key) const {
    const Json& v = At(key);
    if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number() || !v[2].is_number())
      Fail(key, "expected 3 numbers, got " + v.dump());
    const double a = v[0].get<double>();
    if (v[1].get<double>() != a || v[2].get<double>() != a)
      Fail(key, "per-axis values differ " + v.dump() + " (dkvins takes one noise value for all three axes)");
    return a;
  }
  const Json& Array(const std::string& key) const {
    const Json& v = At(key);
    if (!v.is_array()) Fail(key, "expected a list, got " + v.dump());
    return v;
  }
  JsonReader Child(const Json& j, const std::string& key) const { return JsonReader(file_, j, Key(key)); }

 private:
  const std::string& file_;
  const Json& j_;
  std::string path_;
};

SE3 ReadPose(const JsonReader& r) {
  const Quat q(r.Number("qw"), r.Number("qx"), r.Number("qy"), r.Number("qz"));
  if (std::abs(q.norm() - 1.0) > 1e-3) r.Fail("qw", fmt::format("quaternion norm {:.6f} is not 1", q.norm()));
  return SE3(q.normalized(), Vec3(r.Number("px"), r.Number("py"), r.Number("pz")));
}

CameraIntrinsics ReadCamera(const JsonReader& r, const JsonReader& in, const Json& resolution) {
  CameraIntrinsics k;
  k.fx = in.Number("fx");
  k.fy = in.Number("fy");
  k.cx = in.Number("cx");
  k.cy = in.Number("cy");
  const std::string type = r.String("camera_type");
  if (type == "ds") {
    k.distortion = DistortionModel::kDoubleSphere;
    k.coeffs = {in.Number("xi"), in.Number("alpha")};
  } else if (type == "eucm") {
    k.distortion = DistortionModel::kExtendedUnified;
    k.coeffs = {in.Number("alpha"), in.Number("beta")};
  } else if (type == "ucm") {
    k.distortion = DistortionModel::kExtendedUnified;  // the unified model is EUCM with beta = 1
    k.coeffs = {in.Number("alpha"), 1.0};
  } else if (type == "kb4") {
    k.distortion = DistortionModel::kEquidistant;
    k.coeffs = {in.Number("k1"), in.Number("k2"), in.Number("k3"), in.Number("k4")};
  } else if (type == "pinhole") {
    k.distortion = DistortionModel::kNone;
    k.coeffs.clear();
  } else if (type == "pinhole-radtan8") {
    for (const char* extra : {"k3", "k4", "k5", "k6"})
      if (in.Has(extra) && in.Number(extra) != 0.0)
        in.Fail(extra, "pinhole-radtan8 with k3..k6 != 0 is not supported (radtan with k1 k2 p1 p2 only)");
    k.distortion = DistortionModel::kRadialTangential;
    k.coeffs = {in.Number("k1"), in.Number("k2"), in.Number("p1"), in.Number("p2")};
  } else {
    r.Fail("camera_type", "'" + type + "' is not supported (ds, eucm, ucm, kb4, pinhole, pinhole-radtan8)");
  }
  if (!resolution.is_array() || resolution.size() != 2 || !resolution[0].is_number_integer() ||
      !resolution[1].is_number_integer())
    r.Fail("resolution", "expected [width, height], got " + resolution.dump());
  k.width = resolution[0].get<int>();
  k.height = resolution[1].get<int>();
  if (const std::string err = k.Check(); !err.empty()) in.Fail("fx", err);
  return k;
}

}  // namespace

BasaltCalibration ReadBasaltCalibration(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw ConfigError(path + ": cannot open (expected a Basalt calibration JSON)");
  Json doc;
  try {
    doc = Json::parse(f);
  } catch (const Json::exception& e) {
    throw ConfigError(fmt::format("{}: not valid JSON: {}", path, e.what()));
  }
  if (!doc.is_object() || !doc.contains("value0"))
    throw ConfigError(path + ": no \"value0\" object (expected a Basalt calibration JSON)");
  const JsonReader root(path, doc.at("value0"), "value0");
  const Json& poses = root.Array("T_imu_cam");
  const Json& intr = root.Array("intrinsics");
  const Json& res = root.Array("resolution");
  if (poses.empty()) root.Fail("T_imu_cam", "no cameras");
  if (intr.size() != poses.size() || res.size() != poses.size())
    root.Fail("intrinsics", fmt::format("{} cameras in T_imu_cam, {} in intrinsics, {} in resolution", poses.size(),
                                        intr.size(), res.size()));
  BasaltCalibration cal;
  for (size_t i = 0; i < poses.size(); ++i) {
    const std::string idx = fmt::format("[{}]", i);
    const JsonReader cam = root.Child(intr[i], "intrinsics" + idx);
    CameraCalibration c;
    c.camera = Camera(ReadCamera(cam, cam.Child(cam.At("intrinsics"), "intrinsics"), res[i]));
    c.T_B_C = ReadPose(root.Child(poses[i], "T_imu_cam" + idx));
    cal.cameras.push_back(c);
  }
  ImuNoise& z = cal.imu_noise;
  z.rate_hz = root.Number("imu_update_rate");
  z.accel_noise_density = root.Isotropic("accel_noise_std");
  z.gyro_noise_density = root.Isotropic("gyro_noise_std");
  z.accel_random_walk = root.Isotropic("accel_bias_std");
  z.gyro_random_walk = root.Isotropic("gyro_bias_std");
  if (const std::string err = z.Check(); !err.empty()) throw ConfigError(path + ": value0: IMU noise: " + err);
  if (root.Has("cam_time_offset_ns")) {
    const double off = root.Number("cam_time_offset_ns");
    if (std::abs(off) > 1e9) root.Fail("cam_time_offset_ns", fmt::format("{} ns is implausible (> 1 s)", off));
    cal.cam_time_offset_ns = static_cast<Timestamp>(off);
  }
  return cal;
}

}  // namespace dkvins::io
