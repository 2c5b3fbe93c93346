#include "sim/euroc_format.h"

#include <cstdio>
#include <fstream>
#include <sstream>

#include "core/error.h"

namespace dkvins::sim {

void WriteTextFile(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  if (!f) throw DataError(path + ": cannot open for writing");
  f << text;
  if (!f) throw DataError(path + ": write failed");
}

std::string FormatNumber(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*g", digits, v + 0.0);  // + 0.0: no "-0"
  return buf;
}

namespace {

void WriteText(const std::string& path, const std::string& text) { WriteTextFile(path, text); }
std::string Num(double v, int digits = 17) { return FormatNumber(v, digits); }

// Like "%.12g" but always with a decimal point ("1.0", "0.0"), as in the EuRoC files.
std::string YamlNum(double v) {
  std::string s = Num(v, 12);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

}  // namespace

std::string FormatTBS(const Mat4& T) {
  std::ostringstream s;
  s << "T_BS:\n  cols: 4\n  rows: 4\n  data: [";
  for (int r = 0; r < 4; ++r) {
    if (r > 0) s << "         ";
    for (int c = 0; c < 4; ++c) {
      s << YamlNum(T(r, c));
      if (c < 3) s << ", ";
    }
    s << (r < 3 ? ",\n" : "]\n");
  }
  return s.str();
}

void WriteCameraSensorYaml(const std::string& path, const CameraCalibration& cam, const std::string& comment) {
  const CameraIntrinsics& k = cam.camera.intrinsics();
  std::ostringstream s;
  s << "%YAML:1.0\n# General sensor definitions.\nsensor_type: camera\ncomment: " << comment << "\n\n";
  s << "# Sensor extrinsics wrt. the body-frame.\n" << FormatTBS(cam.T_B_C.Matrix()) << "\n";
  s << "# Camera specific definitions.\nrate_hz: " << Num(cam.rate_hz, 12) << "\n";
  s << "resolution: [" << k.width << ", " << k.height << "]\n";
  s << "camera_model: " << CameraModelName(k.distortion) << "\n";
  s << "intrinsics: [" << Num(k.fx, 12) << ", " << Num(k.fy, 12) << ", " << Num(k.cx, 12) << ", "
    << Num(k.cy, 12) << "] #fu, fv, cu, cv\n";
  s << "distortion_model: " << (k.distortion == DistortionModel::kNone ? std::string("none") : ToString(k.distortion))
    << "\n";
  s << "distortion_coefficients: [";
  for (size_t i = 0; i < k.coeffs.size(); ++i) s << (i ? ", " : "") << Num(k.coeffs[i], 12);
  s << "]\n";
  if (cam.rolling_shutter()) s << "line_delay_s: " << Num(cam.line_delay_s, 12) << "  # rolling shutter, row to row\n";
  s << "\n";
  WriteText(path, s.str());
}

void WriteImuSensorYaml(const std::string& path, const ImuNoise& n, const std::string& comment) {
  std::ostringstream s;
  s << "%YAML:1.0\n#Default imu sensor yaml file\nsensor_type: imu\ncomment: " << comment << "\n\n";
  s << "# Sensor extrinsics wrt. the body-frame.\n" << FormatTBS(Mat4::Identity());
  s << "rate_hz: " << Num(n.rate_hz, 12) << "\n\n";
  s << "# inertial sensor noise model parameters (static)\n";
  s << "gyroscope_noise_density: " << Num(n.gyro_noise_density, 12) << "     # [ rad / s / sqrt(Hz) ]   ( gyro \"white noise\" )\n";
  s << "gyroscope_random_walk: " << Num(n.gyro_random_walk, 12) << "       # [ rad / s^2 / sqrt(Hz) ] ( gyro bias diffusion )\n";
  s << "accelerometer_noise_density: " << Num(n.accel_noise_density, 12) << "  # [ m / s^2 / sqrt(Hz) ]   ( accel \"white noise\" )\n";
  s << "accelerometer_random_walk: " << Num(n.accel_random_walk, 12) << "  # [ m / s^3 / sqrt(Hz) ].  ( accel bias diffusion )\n\n";
  WriteText(path, s.str());
}

void WriteGroundTruthSensorYaml(const std::string& path) {
  std::ostringstream s;
  s << "%YAML:1.0\n# General sensor definitions.\nsensor_type: visual-inertial\n"
       "comment: Analytic ground truth of the dkvins simulator (exact body state).\n\n"
       "# Sensor extrinsics wrt. the body-frame. This is the transformation of the\n"
       "# tracking prima to the body frame.\n"
    << FormatTBS(Mat4::Identity());
  WriteText(path, s.str());
}

void WriteBodyYaml(const std::string& path) { WriteText(path, "%YAML:1.0\ncomment: dkvins simulated MAV\n"); }

void WriteCameraCsv(const std::string& path, const std::vector<Timestamp>& stamps) {
  std::string s = "#timestamp [ns],filename\n";
  for (const Timestamp t : stamps) s += std::to_string(t) + "," + std::to_string(t) + ".png\n";
  WriteText(path, s);
}

void WriteImuCsv(const std::string& path, const ImuSamples& imu) {
  std::string s =
      "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],"
      "a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n";
  for (const ImuSample& m : imu) {
    s += std::to_string(m.t);
    for (int i = 0; i < 3; ++i) s += "," + Num(m.gyro(i));
    for (int i = 0; i < 3; ++i) s += "," + Num(m.accel(i));
    s += "\n";
  }
  WriteText(path, s);
}

void WriteGroundTruthCsv(const std::string& path, const std::vector<GroundTruthState>& gt) {
  std::string s =
      "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], "
      "v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], "
      "b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]\n";
  for (const GroundTruthState& g : gt) {
    Quat q = g.T_W_B.so3();
    if (q.w() < 0) q.coeffs() = -q.coeffs();
    s += std::to_string(g.t);
    for (int i = 0; i < 3; ++i) s += "," + Num(g.T_W_B.t()(i));
    s += "," + Num(q.w()) + "," + Num(q.x()) + "," + Num(q.y()) + "," + Num(q.z());
    for (int i = 0; i < 3; ++i) s += "," + Num(g.v_W(i));
    for (int i = 0; i < 3; ++i) s += "," + Num(g.gyro_bias(i));
    for (int i = 0; i < 3; ++i) s += "," + Num(g.accel_bias(i));
    s += "\n";
  }
  WriteText(path, s);
}

}  // namespace dkvins::sim
