// io/kalibr_yaml: the real Kalibr files of ../shared/data/calibrations (UZH-FPV with T_cn_cnm1
// and timeshift_cam_imu, TUM-VI) and hand-written camchains: transforms inverted into dkvins's
// T_B_C, chained cameras, unsupported models refused by name.
#include "io/kalibr_yaml.h"

#include <fstream>

#include <gtest/gtest.h>

#include "core/error.h"
#include "support/error_text.h"
#include "support/test_paths.h"

namespace dkvins::io {
namespace {
namespace fs = std::filesystem;

std::string ErrorOf(const std::function<void()>& f) { return test::ErrorOf<ConfigError>(f); }
using test::WriteFile;

TEST(KalibrYaml, UzhFpvCamchainGivesInvertedExtrinsicsTimeShiftAndConsistentChain) {
  DKVINS_REQUIRE_SHARED("data/calibrations/uzhfpv_indoor/camchain.yaml");
  const auto dir = test::SharedDir() / "data/calibrations/uzhfpv_indoor";
  const auto cams = ReadKalibrCamchain((dir / "camchain.yaml").string());
  ASSERT_EQ(cams.size(), 2u);
  const CameraIntrinsics& k = cams[0].calibration.camera.intrinsics();
  EXPECT_EQ(k.width, 640);
  EXPECT_EQ(k.height, 480);
  EXPECT_DOUBLE_EQ(k.fx, 278.66723066149086);
  EXPECT_DOUBLE_EQ(k.cy, 241.96858910358173);
  EXPECT_EQ(k.distortion, DistortionModel::kEquidistant);
  EXPECT_DOUBLE_EQ(k.coeffs[3], 0.0025242267320687625);
  EXPECT_DOUBLE_EQ(cams[0].timeshift_cam_imu_s, -0.016684572091862235);
  EXPECT_EQ(cams[0].rostopic, "/snappy_cam/stereo_l");
  EXPECT_EQ(cams[1].rostopic, "/snappy_cam/stereo_r");
  // T_cam_imu row 0 is [-0.0282, -0.9996, 1.2e-5, 0.0217]: p_C = T_cam_imu p_I, T_B_C its inverse.
  const Vec3 p_I(0.3, -0.2, 1.5);
  const Vec3 p_C = cams[0].calibration.T_B_C.Inverse() * p_I;
  EXPECT_NEAR(p_C.x(), -0.028228787368606456 * 0.3 + -0.999601488301944 * -0.2 + 1.2175294828553618e-05 * 1.5 +
                           0.02172388268966517,
              1e-9);
  // The stereo baseline: camera 1 about 8 cm from camera 0 (T_cn_cnm1 translation -0.0796 m).
  const SE3 T_c1_c0 = cams[1].calibration.T_B_C.Inverse() * cams[0].calibration.T_B_C;
  EXPECT_NEAR(T_c1_c0.t().x(), -0.07961594300469246, 1e-3);
}

TEST(KalibrYaml, TumViCamchainAndImuYamlRead) {
  DKVINS_REQUIRE_SHARED("data/calibrations/tumvi_512/camchain.yaml");
  const auto dir = test::SharedDir() / "data/calibrations/tumvi_512";
  const auto cams = ReadKalibrCamchain((dir / "camchain.yaml").string());
  ASSERT_EQ(cams.size(), 2u);
  EXPECT_EQ(cams[1].calibration.camera.intrinsics().width, 512);
  EXPECT_EQ(cams[0].timeshift_cam_imu_s, 0.0);
  const KalibrImu imu = ReadKalibrImu((dir / "imu.yaml").string());
  EXPECT_DOUBLE_EQ(imu.noise.accel_noise_density, 0.0028);
  EXPECT_DOUBLE_EQ(imu.noise.gyro_random_walk, 2.2e-05);
  EXPECT_DOUBLE_EQ(imu.noise.rate_hz, 200.0);
  EXPECT_EQ(imu.rostopic, "/imu0");
}

const char* kCam0 = R"(cam0:
  T_cam_imu:
  - [0.0, 1.0, 0.0, 0.1]
  - [-1.0, 0.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 0.0]
  - [0.0, 0.0, 0.0, 1.0]
  camera_model: pinhole
  distortion_coeffs: [-0.28, 0.07, 0.0002, 0.00002]
  distortion_model: radtan
  intrinsics: [458.6, 457.3, 367.2, 248.4]
  resolution: [752, 480]
  rostopic: /cam0/image_raw
)";

TEST(KalibrYaml, CameraWithOnlyTcnCnm1IsChainedToThePreviousCamera) {
  const auto dir = test::ScratchDir();
  const std::string path = WriteFile(dir / "camchain.yaml", std::string(kCam0) + R"(cam1:
  T_cn_cnm1:
  - [1.0, 0.0, 0.0, -0.11]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 0.0]
  - [0.0, 0.0, 0.0, 1.0]
  camera_model: pinhole
  distortion_coeffs: [-0.28, 0.07, 0.0002, 0.00002]
  distortion_model: radtan
  intrinsics: [458.6, 457.3, 367.2, 248.4]
  resolution: [752, 480]
  timeshift_cam_imu: 0.002
)");
  const auto cams = ReadKalibrCamchain(path);
  ASSERT_EQ(cams.size(), 2u);
  const Vec3 p_I(1, 2, 3);
  const Vec3 p_C0 = cams[0].calibration.T_B_C.Inverse() * p_I, p_C1 = cams[1].calibration.T_B_C.Inverse() * p_I;
  EXPECT_TRUE(p_C0.isApprox(Vec3(2.1, -1, 3), 1e-12)) << p_C0.transpose();
  EXPECT_TRUE(p_C1.isApprox(p_C0 - Vec3(0.11, 0, 0), 1e-12)) << p_C1.transpose();
  EXPECT_EQ(cams[1].calibration.camera.intrinsics().distortion, DistortionModel::kRadialTangential);
  EXPECT_DOUBLE_EQ(cams[1].timeshift_cam_imu_s, 0.002);
}

TEST(KalibrYaml, UnsupportedModelsAndInconsistentChainsAreRefusedByName) {
  const auto dir = test::ScratchDir();
  std::string text = kCam0;
  text.replace(text.find("radtan"), 6, "fov");
  std::string e = ErrorOf([&] { ReadKalibrCamchain(WriteFile(dir / "fov.yaml", text)); });
  EXPECT_NE(e.find("key 'cam0.distortion_model': 'fov' is not supported yet"), std::string::npos) << e;
  text = kCam0;
  text.replace(text.find("pinhole"), 7, "omni");
  e = ErrorOf([&] { ReadKalibrCamchain(WriteFile(dir / "omni.yaml", text)); });
  EXPECT_NE(e.find("key 'cam0.camera_model': 'omni' (unified model + radtan, Kalibr's omni-radtan) is not supported"),
            std::string::npos)
      << e;
  text = std::string(kCam0) + R"(cam1:
  T_cam_imu:
  - [0.0, 1.0, 0.0, 0.1]
  - [-1.0, 0.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 0.0]
  - [0.0, 0.0, 0.0, 1.0]
  T_cn_cnm1:
  - [1.0, 0.0, 0.0, -0.11]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 0.0]
  - [0.0, 0.0, 0.0, 1.0]
  camera_model: pinhole
  distortion_coeffs: [0, 0, 0, 0]
  distortion_model: radtan
  intrinsics: [458.6, 457.3, 367.2, 248.4]
  resolution: [752, 480]
)";
  e = ErrorOf([&] { ReadKalibrCamchain(WriteFile(dir / "inconsistent.yaml", text)); });
  EXPECT_NE(e.find("key 'cam1.T_cn_cnm1': disagrees with T_cam_imu"), std::string::npos) << e;
  text = kCam0;
  text.replace(text.find("  - [0.0, 0.0, 0.0, 1.0]"), 24, "  - [0.0, 0.0, 1.0]");
  e = ErrorOf([&] { ReadKalibrCamchain(WriteFile(dir / "rows.yaml", text)); });
  EXPECT_NE(e.find("key 'cam0.T_cam_imu': expected 4 rows of 4 numbers"), std::string::npos) << e;
  e = ErrorOf([&] { ReadKalibrCamchain(WriteFile(dir / "empty.yaml", "foo: 1\n")); });
  EXPECT_NE(e.find("no cam0 (expected a Kalibr camchain.yaml)"), std::string::npos) << e;
  e = ErrorOf([&] { ReadKalibrImu(WriteFile(dir / "imu.yaml", "imu0:\n  update_rate: 200\n")); });
  EXPECT_NE(e.find("accelerometer_noise_density"), std::string::npos) << e;
}

// Kalibr's ds-none and eucm-none: the model's two parameters lead the intrinsics.
TEST(KalibrYaml, DoubleSphereAndExtendedUnifiedCamerasRead) {
  const auto dir = test::ScratchDir();
  auto camchain = [](const std::string& model, const std::string& intrinsics, const std::string& dist = "none",
                     const std::string& coeffs = "[]") {
    return std::string(R"(cam0:
  T_cam_imu:
  - [1.0, 0.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 0.0]
  - [0.0, 0.0, 0.0, 1.0]
  camera_model: )") + model + "\n  distortion_coeffs: " + coeffs + "\n  distortion_model: " + dist +
           "\n  intrinsics: " + intrinsics + "\n  resolution: [512, 512]\n  rostopic: /cam0/image_raw\n";
  };
  auto cams = ReadKalibrCamchain(WriteFile(dir / "ds.yaml", camchain("ds", "[-0.17, 0.59, 158.3, 158.2, 255.0, 256.9]")));
  CameraIntrinsics k = cams[0].calibration.camera.intrinsics();
  EXPECT_EQ(k.distortion, DistortionModel::kDoubleSphere);
  EXPECT_EQ(k.coeffs, (std::vector<double>{-0.17, 0.59}));
  EXPECT_DOUBLE_EQ(k.fx, 158.3);
  EXPECT_DOUBLE_EQ(k.cy, 256.9);
  cams = ReadKalibrCamchain(WriteFile(dir / "eucm.yaml", camchain("eucm", "[0.63, 1.04, 191.1, 191.1, 255.0, 256.9]")));
  k = cams[0].calibration.camera.intrinsics();
  EXPECT_EQ(k.distortion, DistortionModel::kExtendedUnified);
  EXPECT_EQ(k.coeffs, (std::vector<double>{0.63, 1.04}));
  EXPECT_DOUBLE_EQ(k.fx, 191.1);
  cams = ReadKalibrCamchain(
      WriteFile(dir / "equi.yaml", camchain("pinhole", "[190.9, 190.9, 254.9, 256.8]", "equi", "[0.003, 0.0007, -0.002, 0.0002]")));
  EXPECT_EQ(cams[0].calibration.camera.intrinsics().distortion, DistortionModel::kEquidistant);

  std::string e = ErrorOf([&] { ReadKalibrCamchain(WriteFile(dir / "ds4.yaml", camchain("ds", "[158.3, 158.2, 255.0, 256.9]"))); });
  EXPECT_NE(e.find("key 'cam0.intrinsics': camera_model ds expects [xi, alpha, fu, fv, pu, pv], got 4 numbers"),
            std::string::npos)
      << e;
  e = ErrorOf([&] {
    ReadKalibrCamchain(WriteFile(dir / "dsradtan.yaml", camchain("ds", "[-0.17, 0.59, 158.3, 158.2, 255.0, 256.9]",
                                                                 "radtan", "[0.1, 0, 0, 0]")));
  });
  EXPECT_NE(e.find("key 'cam0.distortion_model': camera_model ds takes distortion_model none"), std::string::npos) << e;
  e = ErrorOf([&] { ReadKalibrCamchain(WriteFile(dir / "dsbad.yaml", camchain("ds", "[-0.17, 1.5, 158.3, 158.2, 255.0, 256.9]"))); });
  EXPECT_NE(e.find("alpha must be in [0, 1)"), std::string::npos) << e;
}

}  // namespace
}  // namespace dkvins::io
