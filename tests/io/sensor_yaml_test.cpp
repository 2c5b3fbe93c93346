#include "io/sensor_yaml.h"

#include <fstream>
#include <iterator>

#include <gtest/gtest.h>

#include "core/error.h"
#include "support/error_text.h"
#include "support/test_paths.h"

namespace dkvins::io {
namespace {

namespace fs = std::filesystem;

const char* kMicro = "data/euroc_v101_micro/mav0";

std::string ErrorOf(const std::function<void()>& f) { return test::ErrorOf<ConfigError>(f); }
using test::WriteFile;

TEST(SensorYaml, ReadsEurocCam0) {
  DKVINS_REQUIRE_SHARED(kMicro);
  const auto cal = ReadCameraSensorYaml((test::SharedDir() / kMicro / "cam0/sensor.yaml").string());
  const CameraIntrinsics& k = cal.camera.intrinsics();
  EXPECT_EQ(k.width, 752);
  EXPECT_EQ(k.height, 480);
  EXPECT_DOUBLE_EQ(k.fx, 458.654);
  EXPECT_DOUBLE_EQ(k.fy, 457.296);
  EXPECT_DOUBLE_EQ(k.cx, 367.215);
  EXPECT_DOUBLE_EQ(k.cy, 248.375);
  EXPECT_EQ(k.distortion, DistortionModel::kRadialTangential);
  ASSERT_EQ(k.coeffs.size(), 4u);
  EXPECT_DOUBLE_EQ(k.coeffs[0], -0.28340811);
  EXPECT_DOUBLE_EQ(k.coeffs[3], 1.76187114e-05);
  EXPECT_DOUBLE_EQ(cal.rate_hz, 20.0);
  EXPECT_NEAR(cal.T_B_C.t().x(), -0.0216401454975, 1e-12);
  EXPECT_NEAR(cal.T_B_C.t().y(), -0.064676986768, 1e-12);
  EXPECT_NEAR(cal.T_B_C.R()(0, 1), -0.999880929698, 1e-6);
  EXPECT_NEAR(cal.T_B_C.R()(2, 0), -0.0257744366974, 1e-6);
}

TEST(SensorYaml, ReadsEurocImu) {
  DKVINS_REQUIRE_SHARED(kMicro);
  const auto cal = ReadImuSensorYaml((test::SharedDir() / kMicro / "imu0/sensor.yaml").string());
  EXPECT_DOUBLE_EQ(cal.noise.gyro_noise_density, 1.6968e-04);
  EXPECT_DOUBLE_EQ(cal.noise.gyro_random_walk, 1.9393e-05);
  EXPECT_DOUBLE_EQ(cal.noise.accel_noise_density, 2.0e-3);
  EXPECT_DOUBLE_EQ(cal.noise.accel_random_walk, 3.0e-3);
  EXPECT_DOUBLE_EQ(cal.noise.rate_hz, 200.0);
  EXPECT_LT(cal.T_B_I.Log().norm(), 1e-12);
}

CameraCalibration SomeCamera(DistortionModel m) {
  CameraIntrinsics k;
  k.distortion = m;
  if (m == DistortionModel::kNone) k.coeffs.clear();
  if (m == DistortionModel::kEquidistant) k.coeffs = {0.0034, 0.0007, -0.0020, 0.0002};
  if (m == DistortionModel::kDoubleSphere) k.coeffs = {-0.17213086034353243, 0.5931177593944744};
  if (m == DistortionModel::kExtendedUnified) k.coeffs = {0.6291060881178562, 1.0418067381860868};
  CameraCalibration c{Camera(k), SE3(so3::ExpQuat(Vec3(0.1, -0.4, 2.0)), Vec3(0.1, -0.02, 0.003)), 30.0};
  return c;
}

TEST(SensorYaml, CameraWriteReadRoundTrip) {
  const fs::path dir = test::ScratchDir();
  for (auto m : {DistortionModel::kNone, DistortionModel::kRadialTangential, DistortionModel::kEquidistant,
                 DistortionModel::kDoubleSphere, DistortionModel::kExtendedUnified}) {
    const CameraCalibration c = SomeCamera(m);
    const std::string path = (dir / "sensor.yaml").string();
    WriteCameraSensorYaml(path, c, "sim \"cam\"");
    std::ifstream in(path);
    std::string first;
    std::getline(in, first);
    EXPECT_EQ(first, "%YAML:1.0");
    const CameraCalibration r = ReadCameraSensorYaml(path);
    EXPECT_TRUE(r.camera.intrinsics() == c.camera.intrinsics()) << ToString(m);
    EXPECT_DOUBLE_EQ(r.rate_hz, 30.0);
    EXPECT_LT(r.T_B_C.Minus(c.T_B_C).norm(), 1e-14);
  }
}

// camera_model names the fisheye models as Kalibr does (ds, eucm); it must agree with
// distortion_model, and the coefficient count is the model's.
TEST(SensorYaml, FisheyeCameraModelMustMatchDistortionModel) {
  const fs::path dir = test::ScratchDir();
  const std::string path = (dir / "sensor.yaml").string();
  WriteCameraSensorYaml(path, SomeCamera(DistortionModel::kDoubleSphere));
  std::ifstream in(path);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_NE(text.find("camera_model: ds\n"), std::string::npos) << text;
  ASSERT_NE(text.find("distortion_model: double-sphere\n"), std::string::npos) << text;
  auto error_for = [&](const std::string& from, const std::string& to) {
    std::string t = text;
    t.replace(t.find(from), from.size(), to);
    std::ofstream(path) << t;
    return test::ErrorOf<ConfigError>([&] { ReadCameraSensorYaml(path); });
  };
  std::string e = error_for("camera_model: ds", "camera_model: pinhole");
  EXPECT_NE(e.find("key 'camera_model': 'pinhole' does not go with distortion_model double-sphere"), std::string::npos)
      << e;
  e = error_for("camera_model: ds", "camera_model: omni");
  EXPECT_NE(e.find("expected pinhole, ds or eucm, got 'omni'"), std::string::npos) << e;
  e = error_for("distortion_coefficients: [", "distortion_coefficients: [0.1, ");
  EXPECT_NE(e.find("double-sphere needs 2 coefficients, got 3"), std::string::npos) << e;
}

TEST(SensorYaml, ImuWriteReadRoundTrip) {
  ImuCalibration c;
  c.noise.gyro_noise_density = 1.1e-4;
  c.noise.accel_random_walk = 4.5e-3;
  c.noise.rate_hz = 400;
  c.T_B_I = SE3(so3::ExpQuat(Vec3(0.0, 0.01, 0.02)), Vec3(0.01, 0.0, 0.0));
  const std::string path = (test::ScratchDir() / "imu.yaml").string();
  WriteImuSensorYaml(path, c);
  const ImuCalibration r = ReadImuSensorYaml(path);
  EXPECT_EQ(r.noise.gyro_noise_density, 1.1e-4);
  EXPECT_EQ(r.noise.gyro_random_walk, c.noise.gyro_random_walk);
  EXPECT_EQ(r.noise.accel_noise_density, c.noise.accel_noise_density);
  EXPECT_EQ(r.noise.accel_random_walk, 4.5e-3);
  EXPECT_EQ(r.noise.rate_hz, 400.0);
  EXPECT_LT(r.T_B_I.Minus(c.T_B_I).norm(), 1e-14);
}

std::string CamYaml(const std::string& tbs, const std::string& extra = "") {
  return "%YAML:1.0\nsensor_type: camera\nT_BS:\n  cols: 4\n  rows: 4\n  data: [" + tbs +
         "]\nrate_hz: 20\nresolution: [752, 480]\ncamera_model: pinhole\n"
         "intrinsics: [458.654, 457.296, 367.215, 248.375]\n" +
         (extra.empty() ? "distortion_model: radial-tangential\n"
                          "distortion_coefficients: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]\n"
                        : extra);
}

TEST(SensorYaml, RejectsNonRigidTransform) {
  const fs::path dir = test::ScratchDir();
  const std::string ok = "1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1";
  EXPECT_EQ(ErrorOf([&] { ReadCameraSensorYaml(WriteFile(dir / "ok.yaml", CamYaml(ok))); }), "");
  const std::string scaled = ErrorOf(
      [&] { ReadCameraSensorYaml(WriteFile(dir / "scaled.yaml", CamYaml("1.1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1"))); });
  EXPECT_NE(scaled.find("scaled.yaml"), std::string::npos) << scaled;
  EXPECT_NE(scaled.find("T_BS"), std::string::npos) << scaled;
  EXPECT_NE(scaled.find("orthonormal"), std::string::npos) << scaled;
  const std::string row = ErrorOf(
      [&] { ReadCameraSensorYaml(WriteFile(dir / "row.yaml", CamYaml("1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,1,1"))); });
  EXPECT_NE(row.find("last row"), std::string::npos) << row;
  const std::string refl = ErrorOf(
      [&] { ReadCameraSensorYaml(WriteFile(dir / "refl.yaml", CamYaml("-1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1"))); });
  EXPECT_NE(refl.find("determinant"), std::string::npos) << refl;
  const std::string shortm =
      ErrorOf([&] { ReadCameraSensorYaml(WriteFile(dir / "short.yaml", CamYaml("1,0,0,0, 0,1,0,0"))); });
  EXPECT_NE(shortm.find("16"), std::string::npos) << shortm;
}

TEST(SensorYaml, ErrorsNameFileAndKey) {
  const fs::path dir = test::ScratchDir();
  const std::string I = "1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1";
  auto err = [&](const std::string& name, const std::string& text) {
    return ErrorOf([&] { ReadCameraSensorYaml(WriteFile(dir / name, text)); });
  };
  std::string e = err("coeffs.yaml", CamYaml(I, "distortion_model: radtan\ndistortion_coefficients: [0.1, 0.2]\n"));
  EXPECT_NE(e.find("coeffs.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("distortion_coefficients"), std::string::npos) << e;
  e = err("model.yaml", CamYaml(I, "distortion_model: double-sphere\ndistortion_coefficients: []\n"));
  EXPECT_NE(e.find("distortion_model"), std::string::npos) << e;
  e = err("text.yaml", CamYaml(I, "distortion_model: radtan\ndistortion_coefficients: [a, b, c, d]\n"));
  EXPECT_NE(e.find("text.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("distortion_coefficients"), std::string::npos) << e;
  e = err("missing.yaml", "%YAML:1.0\nsensor_type: camera\nrate_hz: 20\n");
  EXPECT_NE(e.find("missing.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("T_BS"), std::string::npos) << e;
  e = err("broken.yaml", "%YAML:1.0\nT_BS: [1, 2\nrate_hz: {\n");
  EXPECT_NE(e.find("broken.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("line"), std::string::npos) << e;
  e = ErrorOf([&] { ReadImuSensorYaml(WriteFile(dir / "imu.yaml", "%YAML:1.0\nT_BS:\n  rows: 4\n  cols: 4\n  data: [" + I +
                                                                          "]\nrate_hz: 200\ngyroscope_noise_density: -1\n"
                                                                          "gyroscope_random_walk: 1\naccelerometer_noise_density: 1\n"
                                                                          "accelerometer_random_walk: 1\n")); });
  EXPECT_NE(e.find("imu.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("'gyroscope_noise_density'"), std::string::npos) << e;
  e = ErrorOf([&] { ReadImuSensorYaml(WriteFile(dir / "cam_as_imu.yaml", CamYaml(I))); });
  EXPECT_NE(e.find("sensor_type"), std::string::npos) << e;
  e = ErrorOf([&] { ReadCameraSensorYaml((dir / "nonexistent.yaml").string()); });
  EXPECT_NE(e.find("nonexistent.yaml"), std::string::npos) << e;
}

// Rolling shutter: line_delay_s is optional (0, global shutter), written only when set, and read back.
TEST(SensorYaml, LineDelayIsOptionalAndRoundTrips) {
  const fs::path dir = test::ScratchDir();
  const std::string I = "1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1";
  EXPECT_EQ(ReadCameraSensorYaml(WriteFile(dir / "global.yaml", CamYaml(I))).line_delay_s, 0.0);
  CameraCalibration c = SomeCamera(DistortionModel::kRadialTangential);
  EXPECT_EQ(CameraSensorYamlString(c).find("line_delay_s"), std::string::npos);
  c.line_delay_s = 3e-5;
  const std::string path = (dir / "rolling.yaml").string();
  WriteCameraSensorYaml(path, c);
  EXPECT_EQ(ReadCameraSensorYaml(path).line_delay_s, 3e-5);
}

TEST(SensorYaml, LineDelayMustBeNonNegativeAndReadOutWithinAFrame) {
  const fs::path dir = test::ScratchDir();
  const std::string I = "1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1";
  auto err = [&](const std::string& name, const std::string& value) {
    return ErrorOf([&] { ReadCameraSensorYaml(WriteFile(dir / name, CamYaml(I) + "line_delay_s: " + value + "\n")); });
  };
  EXPECT_EQ(err("ok.yaml", "3.0e-5"), "");
  for (const auto& [name, value] : std::vector<std::pair<std::string, std::string>>{
           {"negative.yaml", "-1e-5"}, {"slow.yaml", "1.1e-4"}, {"text.yaml", "fast"}, {"nan.yaml", ".nan"}}) {
    const std::string e = err(name, value);  // 480 rows at 20 Hz: at most 1.04e-4 s a row
    EXPECT_NE(e.find(name), std::string::npos) << e;
    EXPECT_NE(e.find("line_delay_s"), std::string::npos) << e;
  }
}

}  // namespace
}  // namespace dkvins::io
