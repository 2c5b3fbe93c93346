// io/basalt_calib: Basalt's calibration JSONs of ../shared/data/calibrations/basalt (EuRoC and
// TUM-VI double sphere and extended unified, T265 kb4), and the models checked against each other
// on one real lens: the EuRoC cam0 calibrated as DS, EUCM (Basalt) and pinhole-radtan (EuRoC).
#include "io/basalt_calib.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "core/error.h"
#include "io/sensor_yaml.h"
#include "support/error_text.h"
#include "support/test_paths.h"

namespace dkvins::io {
namespace {

std::string BasaltFile(const std::string& name) {
  return (test::SharedDir() / "data/calibrations/basalt" / name).string();
}

double AngleDeg(const Quat& q) { return 2.0 * std::acos(std::min(1.0, std::abs(q.w()))) * 180.0 / M_PI; }

struct PixelErrors {
  std::vector<double> px;
  int failed = 0;  // pixels the first model could not unproject or the second could not project
  double Quantile(double q) {
    std::sort(px.begin(), px.end());
    return px.empty() ? NAN : px[static_cast<size_t>(q * static_cast<double>(px.size() - 1))];
  }
};

// Every `step`-th pixel of `from`'s image: unprojected by `from`, rotated into `to`'s frame
// (p_to = R_to_from p_from), projected by `to`; the distance to where it started.
PixelErrors CrossProject(const Camera& from, const Camera& to, const Mat3& R_to_from, double step) {
  PixelErrors e;
  for (double v = 0; v <= from.height() - 1; v += step) {
    for (double u = 0; u <= from.width() - 1; u += step) {
      Vec3 b;
      Vec2 uv;
      if (!from.Unproject(Vec2(u, v), &b) || !to.Project(R_to_from * b, &uv)) {
        ++e.failed;
        continue;
      }
      e.px.push_back((uv - Vec2(u, v)).norm());
    }
  }
  return e;
}

TEST(BasaltCalib, EurocDoubleSphereFileReadWithExtrinsicsAndImuNoise) {
  DKVINS_REQUIRE_SHARED("data/calibrations/basalt/euroc_ds_calib.json");
  const BasaltCalibration cal = ReadBasaltCalibration(BasaltFile("euroc_ds_calib.json"));
  ASSERT_EQ(cal.cameras.size(), 2u);
  const CameraIntrinsics& k = cal.cameras[0].camera.intrinsics();
  EXPECT_EQ(k.distortion, DistortionModel::kDoubleSphere);
  EXPECT_EQ(k.width, 752);
  EXPECT_EQ(k.height, 480);
  EXPECT_DOUBLE_EQ(k.fx, 349.7560023050409);
  EXPECT_DOUBLE_EQ(k.coeffs[0], -0.2409573942178872);  // xi
  EXPECT_DOUBLE_EQ(k.coeffs[1], 0.566996899163044);    // alpha
  // T_imu_cam is camera -> IMU: its translation is the camera's position in the body.
  EXPECT_NEAR(cal.cameras[0].T_B_C.t().x(), -0.016774788924641534, 1e-15);
  EXPECT_NEAR(cal.cameras[0].T_B_C.so3().z(), 0.7017845426564943, 1e-9);
  // The stereo baseline is EuRoC's 11 cm.
  EXPECT_NEAR((cal.cameras[1].T_B_C.t() - cal.cameras[0].T_B_C.t()).norm(), 0.11, 0.005);
  EXPECT_DOUBLE_EQ(cal.imu_noise.rate_hz, 200.0);
  EXPECT_DOUBLE_EQ(cal.imu_noise.accel_noise_density, 0.016);
  EXPECT_DOUBLE_EQ(cal.imu_noise.gyro_random_walk, 0.0001);
  EXPECT_EQ(cal.cam_time_offset_ns, 0);
}

TEST(BasaltCalib, TumViAndT265FilesReadWithTheirModels) {
  DKVINS_REQUIRE_SHARED("data/calibrations/basalt/tumvi_512_ds_calib.json");
  const struct {
    const char* file;
    DistortionModel model;
    int width;
  } cases[] = {{"tumvi_512_ds_calib.json", DistortionModel::kDoubleSphere, 512},
               {"tumvi_512_eucm_calib.json", DistortionModel::kExtendedUnified, 512},
               {"euroc_eucm_calib.json", DistortionModel::kExtendedUnified, 752},
               {"t265_kb4_calib.json", DistortionModel::kEquidistant, 848}};
  for (const auto& c : cases) {
    const BasaltCalibration cal = ReadBasaltCalibration(BasaltFile(c.file));
    ASSERT_EQ(cal.cameras.size(), 2u) << c.file;
    EXPECT_EQ(cal.cameras[1].camera.intrinsics().distortion, c.model) << c.file;
    EXPECT_EQ(cal.cameras[1].camera.width(), c.width) << c.file;
    // Every one of these lenses sees past 90 deg somewhere in the image, except EuRoC's.
    Vec3 b;
    ASSERT_TRUE(cal.cameras[0].camera.Unproject(Vec2(0, 0), &b)) << c.file;
    if (c.width != 752) {
      EXPECT_LT(b.z(), 0.2) << c.file;
    }
  }
}

// The issue's check of the models against independent calibrations of one real lens.
TEST(BasaltCalib, EurocCam0DoubleSphereExtendedUnifiedAndRadtanCalibrationsAgree) {
  DKVINS_REQUIRE_SHARED("data/calibrations/basalt/euroc_eucm_calib.json");
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro/mav0/cam0/sensor.yaml");
  const CameraCalibration ds = ReadBasaltCalibration(BasaltFile("euroc_ds_calib.json")).cameras[0];
  const CameraCalibration eucm = ReadBasaltCalibration(BasaltFile("euroc_eucm_calib.json")).cameras[0];
  const CameraCalibration radtan =
      ReadCameraSensorYaml((test::SharedDir() / "data/euroc_v101_micro/mav0/cam0/sensor.yaml").string());

  // DS -> EUCM over the whole image (both Basalt calibrations, one camera frame). Measured:
  // median 0.005 px, 99 % of pixels within 0.02 px, 99.9 % within 0.043 px; only the extreme
  // top-right corner (u >= 744, v <= 6, 56 deg off axis, outside what the calibration board
  // covered) reaches 0.066 px (an independent Python evaluation of the paper's formulas gives the
  // same numbers).
  for (const auto& [from, to] : {std::pair(&ds, &eucm), std::pair(&eucm, &ds)}) {
    PixelErrors e = CrossProject(from->camera, to->camera, Mat3::Identity(), 2.0);
    EXPECT_EQ(e.failed, 0);
    EXPECT_LT(e.Quantile(0.5), 0.01);
    EXPECT_LT(e.Quantile(0.99), 0.02);
    EXPECT_LT(e.Quantile(0.999), 0.05);
    EXPECT_LT(e.Quantile(1.0), 0.07);
  }
  PixelErrors de = CrossProject(ds.camera, eucm.camera, Mat3::Identity(), 2.0);

  // radtan -> DS / EUCM, with the rotation between the calibrations' camera frames.
  const SE3 T_ds_radtan = ds.T_B_C.Inverse() * radtan.T_B_C;
  EXPECT_NEAR(AngleDeg(T_ds_radtan.so3()), 0.34, 0.03);
  for (const CameraCalibration* fish : {&ds, &eucm}) {
    const Mat3 R = (fish->T_B_C.Inverse() * radtan.T_B_C).so3().toRotationMatrix();
    PixelErrors e = CrossProject(radtan.camera, fish->camera, R, 2.0);
    EXPECT_EQ(e.failed, 0);
    const double median = e.Quantile(0.5), p95 = e.Quantile(0.95);
    EXPECT_NEAR(median, 1.0, 0.25) << ToString(fish->camera.intrinsics().distortion);
    EXPECT_NEAR(p95, 1.7, 0.35) << ToString(fish->camera.intrinsics().distortion);
    std::printf("radtan -> %s: median %.3f px, p95 %.3f px, max %.3f px\n",
                ToString(fish->camera.intrinsics().distortion).c_str(), median, p95, e.Quantile(1.0));
  }
  std::printf("ds -> eucm: median %.4f px, max %.4f px; rotation radtan/ds frames %.3f deg\n", de.Quantile(0.5),
              de.Quantile(1.0), AngleDeg(T_ds_radtan.so3()));
}

TEST(BasaltCalib, BadFilesGiveErrorsNamingFileAndKey) {
  const auto dir = test::ScratchDir();
  auto err = [&](const std::string& name, const std::string& text) {
    return test::ErrorOf<ConfigError>([&] { ReadBasaltCalibration(test::WriteFile(dir / name, text)); });
  };
  const std::string cam = R"({"camera_type": "ds", "intrinsics": {"fx": 300, "fy": 300, "cx": 320, "cy": 240,
      "xi": -0.2, "alpha": 0.57}})";
  auto file = [&](const std::string& intrinsics, const std::string& extra = "") {
    return R"({"value0": {"T_imu_cam": [{"px": 0, "py": 0, "pz": 0, "qx": 0, "qy": 0, "qz": 0, "qw": 1}],
      "intrinsics": [)" + intrinsics + R"(], "resolution": [[640, 480]], "imu_update_rate": 200,
      "accel_noise_std": [0.016, 0.016, 0.016], "gyro_noise_std": [0.0003, 0.0003, 0.0003],
      "accel_bias_std": [0.001, 0.001, 0.001], "gyro_bias_std": [0.0001, 0.0001, 0.0001])" + extra + "}}";
  };
  EXPECT_EQ(ReadBasaltCalibration(test::WriteFile(dir / "ok.json", file(cam))).cameras.size(), 1u);
  std::string e = err("notjson.json", "{ nope");
  EXPECT_NE(e.find("notjson.json: not valid JSON"), std::string::npos) << e;
  e = err("novalue.json", "{}");
  EXPECT_NE(e.find("no \"value0\""), std::string::npos) << e;
  std::string c = cam;
  c.replace(c.find("\"ds\""), 4, "\"fov\"");
  e = err("fov.json", file(c));
  EXPECT_NE(e.find("key 'value0.intrinsics[0].camera_type': 'fov' is not supported"), std::string::npos) << e;
  c = cam;
  c.replace(c.find("\"xi\": -0.2, "), 12, "");
  e = err("noxi.json", file(c));
  EXPECT_NE(e.find("key 'value0.intrinsics[0].intrinsics.xi': missing"), std::string::npos) << e;
  c = cam;
  c.replace(c.find("0.57"), 4, "1.5");
  e = err("alpha.json", file(c));
  EXPECT_NE(e.find("alpha must be in [0, 1)"), std::string::npos) << e;
  e = err("two.json", file(cam + ", " + cam));
  EXPECT_NE(e.find("1 cameras in T_imu_cam, 2 in intrinsics"), std::string::npos) << e;
  e = err("offset.json", file(cam, R"(, "cam_time_offset_ns": 5e9)"));
  EXPECT_NE(e.find("cam_time_offset_ns"), std::string::npos) << e;
}

}  // namespace
}  // namespace dkvins::io
