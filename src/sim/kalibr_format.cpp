#include "sim/kalibr_format.h"

#include <sstream>

#include "sim/euroc_format.h"

namespace dkvins::sim {
namespace {

std::string Num(double v) { return FormatNumber(v); }

std::string List(const std::vector<double>& v) {
  std::string s = "[";
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + Num(v[i]);
  return s + "]";
}

// "  NAME:\n  - [r0]\n  - [r1] ..." as Kalibr writes 4x4 matrices.
std::string Rows(const std::string& name, const Mat4& T) {
  std::string s = "  " + name + ":\n";
  for (int r = 0; r < 4; ++r) s += "  - " + List({T(r, 0), T(r, 1), T(r, 2), T(r, 3)}) + "\n";
  return s;
}

// Kalibr's camera_model, distortion_model and intrinsics of a camera.
void ModelKeys(const CameraIntrinsics& k, std::ostringstream* s) {
  std::vector<double> in = {k.fx, k.fy, k.cx, k.cy};
  std::string model = "pinhole", dist, coeffs = List(k.coeffs);
  switch (k.distortion) {
    case DistortionModel::kNone: dist = "none"; break;
    case DistortionModel::kRadialTangential: dist = "radtan"; break;
    case DistortionModel::kEquidistant: dist = "equidistant"; break;
    case DistortionModel::kDoubleSphere:
    case DistortionModel::kExtendedUnified:
      model = k.distortion == DistortionModel::kDoubleSphere ? "ds" : "eucm";
      in.insert(in.begin(), k.coeffs.begin(), k.coeffs.end());  // [xi, alpha | alpha, beta, fu, fv, pu, pv]
      dist = "none";
      coeffs = "[]";
      break;
  }
  *s << "  camera_model: " << model << "\n  distortion_coeffs: " << coeffs << "\n  distortion_model: " << dist
     << "\n  intrinsics: " << List(in) << "\n";
}

}  // namespace

void WriteKalibrCamchain(const std::string& path, const std::vector<CameraCalibration>& cams, const std::string& comment) {
  std::ostringstream s;
  s << "# " << comment << "\n";
  for (size_t i = 0; i < cams.size(); ++i) {
    const CameraIntrinsics& k = cams[i].camera.intrinsics();
    s << "cam" << i << ":\n" << Rows("T_cam_imu", cams[i].T_B_C.Inverse().Matrix());
    if (i > 0) s << Rows("T_cn_cnm1", (cams[i].T_B_C.Inverse() * cams[i - 1].T_B_C).Matrix());
    s << "  cam_overlaps: [" << (i == 0 ? 1 : 0) << "]\n";
    ModelKeys(k, &s);
    s << "  resolution: [" << k.width << ", " << k.height << "]\n";
    s << "  rostopic: /cam" << i << "/image_raw\n  timeshift_cam_imu: 0.0\n";
  }
  WriteTextFile(path, s.str());
}

void WriteKalibrImu(const std::string& path, const ImuNoise& n, bool under_imu0, const std::string& comment) {
  const std::string in = under_imu0 ? "  " : "";
  std::ostringstream s;
  s << "# " << comment << "\n" << (under_imu0 ? "imu0:\n" : "");
  s << in << "accelerometer_noise_density: " << Num(n.accel_noise_density) << "  # m/s^2/sqrt(Hz)\n";
  s << in << "accelerometer_random_walk: " << Num(n.accel_random_walk) << "  # m/s^3/sqrt(Hz)\n";
  s << in << "gyroscope_noise_density: " << Num(n.gyro_noise_density) << "  # rad/s/sqrt(Hz)\n";
  s << in << "gyroscope_random_walk: " << Num(n.gyro_random_walk) << "  # rad/s^2/sqrt(Hz)\n";
  s << in << "rostopic: /imu0\n" << in << "update_rate: " << Num(n.rate_hz) << "\n";
  WriteTextFile(path, s.str());
}

}  // namespace dkvins::sim
