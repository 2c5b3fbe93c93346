// sim/kalibr_format and sim/layout_writers: the Kalibr files the simulator writes for its TUM-VI
// and UZH-FPV layouts read back (io/kalibr_yaml.h) as the rig they describe, for every camera
// model; layout names parse and bad ones are refused by name.
#include "sim/kalibr_format.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "io/kalibr_yaml.h"
#include "io/euroc_calibration.h"
#include "sim/layout_writers.h"
#include "sim/sim_cameras.h"
#include "support/error_text.h"
#include "support/test_paths.h"

namespace dkvins::sim {
namespace {

TEST(KalibrFormat, CamchainOfEverySimulatedRigReadsBackAsTheSameRig) {
  const auto dir = test::ScratchDir();
  for (SimCamera cam : {SimCamera::kRadtan, SimCamera::kKannalaBrandt, SimCamera::kDoubleSphere, SimCamera::kExtendedUnified}) {
    const std::vector<CameraCalibration> rig = SimStereoRig(cam);
    const std::string path = (dir / ("camchain_" + ToString(cam) + ".yaml")).string();
    WriteKalibrCamchain(path, rig, "test rig");
    const std::vector<io::KalibrCamera> read = io::ReadKalibrCamchain(path);  // also checks T_cn_cnm1 against T_cam_imu
    ASSERT_EQ(read.size(), 2u) << ToString(cam);
    for (size_t c = 0; c < 2; ++c) {
      EXPECT_TRUE(read[c].calibration.camera.intrinsics() == rig[c].camera.intrinsics()) << ToString(cam) << " cam" << c;
      EXPECT_NEAR((read[c].calibration.T_B_C.Matrix() - rig[c].T_B_C.Matrix()).norm(), 0.0, 1e-12) << ToString(cam);
      EXPECT_EQ(read[c].timeshift_cam_imu_s, 0.0);
      EXPECT_EQ(read[c].rostopic, "/cam" + std::to_string(c) + "/image_raw");
    }
  }
}

TEST(KalibrFormat, ImuNoiseReadsBackInBothKalibrForms) {
  const auto dir = test::ScratchDir();
  ImuNoise n = io::EurocImuNoise();
  n.rate_hz = 100.0;
  for (bool under_imu0 : {false, true}) {
    const std::string path = (dir / (under_imu0 ? "imu0.yaml" : "top.yaml")).string();
    WriteKalibrImu(path, n, under_imu0, "test imu");
    const io::KalibrImu r = io::ReadKalibrImu(path);
    EXPECT_EQ(r.noise.accel_noise_density, n.accel_noise_density);
    EXPECT_EQ(r.noise.gyro_random_walk, n.gyro_random_walk);
    EXPECT_EQ(r.noise.rate_hz, 100.0);
  }
}

TEST(LayoutWriters, LayoutNamesParseAndUnknownOnesAreRefused) {
  EXPECT_EQ(ParseSimLayout("tumvi"), SimLayout::kTumvi);
  EXPECT_EQ(ToString(ParseSimLayout("uzhfpv")), "uzhfpv");
  EXPECT_EQ(LayoutEntries(SimLayout::kEuroc), std::vector<std::string>{"mav0"});
  EXPECT_EQ(ToString(ParseSimLayout("rosbag")), "rosbag");
  EXPECT_EQ(LayoutEntries(SimLayout::kRosbag),
            (std::vector<std::string>{"sim.bag", "camchain.yaml", "imu.yaml", "groundtruth.csv"}));
  EXPECT_EQ(test::ErrorOf<ConfigError>([] { ParseSimLayout("kitti"); }),
            "--layout 'kitti': expected euroc, tumvi, uzhfpv or rosbag");
}

}  // namespace
}  // namespace dkvins::sim
