// pipeline::BagFrameSource on bags written by python3-rosbag from a simulated EuRoC sequence:
// the frames (stamps, images, IMU windows) equal the folder's, for each compression and image
// encoding (so a deterministic run on the bag writes the folder's trajectory: bag_run_test.cpp);
// topics and calibration are chosen as a user would expect, with clear errors otherwise.
#include <gtest/gtest.h>

#include <fstream>
#include <iomanip>

#include "core/error.h"
#include "pipeline/bag_frame_source.h"
#include "io/euroc_calibration.h"
#include "sim/euroc_writer.h"
#include "sim/sim_options.h"
#include "bag_sequence_fixture.h"
#include "support/bag_writer.h"
#include "support/shared_product.h"
#include "support/error_text.h"
#include "support/test_paths.h"

namespace dkvins::pipeline {
namespace {
namespace fs = std::filesystem;

using BagFrameSourceTest = test::BagSequenceFixture;

TEST_F(BagFrameSourceTest, FramesEqualTheFoldersForEveryCompression) {
  for (const std::string comp : {"none", "bz2", "lz4"}) {
    SCOPED_TRACE(comp);
    DKVINS_WRITE_BAG_OR_SKIP(Seq(), Bag(comp), comp);
    EurocFrameSource folder(Seq().string());
    BagFrameSource bag(Bag(comp).string(), WithCalib());
    ExpectSameFrames(folder, bag);
  }
}

TEST_F(BagFrameSourceTest, ColourAndPngImagesGiveTheFoldersFrames) {
  for (const std::string enc : {"bgr8", "png"}) {
    SCOPED_TRACE(enc);
    DKVINS_WRITE_BAG_OR_SKIP(Seq(), Bag(enc), "lz4", enc);
    EurocFrameSource folder(Seq().string());
    BagFrameSource bag(Bag(enc).string(), WithCalib());
    ExpectSameFrames(folder, bag);
  }
}

TEST_F(BagFrameSourceTest, EurocBagWithoutCalibUsesEurocsCalibration) {
  DKVINS_WRITE_BAG_OR_SKIP(Seq(), Bag("lz4"), "lz4");
  BagFrameSource bag(Bag("lz4").string());
  EXPECT_NE(bag.calibration_source().find("EuRoC"), std::string::npos);
  const auto rig = io::EurocStereoRig();
  ASSERT_EQ(bag.cameras().size(), 2u);
  for (size_t c = 0; c < 2; ++c) {
    EXPECT_EQ(bag.cameras()[c].camera.width(), rig[c].camera.width());
    EXPECT_EQ(bag.cameras()[c].T_B_C.Matrix(), rig[c].T_B_C.Matrix());
  }
  EXPECT_EQ(bag.imu_noise().gyro_noise_density, io::EurocImuNoise().gyro_noise_density);
  EXPECT_TRUE(bag.has_imu());
}

// Real data: the EuRoC slice (95 frames of V1_01, cam1 rows with missing PNGs) as a bag, read
// without --calib: EuRoC's built-in calibration equals the slice's sensor.yaml files and the
// frames equal the folder's (so runs agree: `dkvins run` on both wrote identical trajectories).
TEST_F(BagFrameSourceTest, RealEurocSliceAsBagGivesTheFoldersFramesAndCalibration) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro/mav0/cam0/data.csv");
  const fs::path micro = test::SharedDir() / "data/euroc_v101_micro";
  DKVINS_WRITE_BAG_OR_SKIP(micro, Bag("micro"), "lz4");
  EurocFrameSource folder(micro.string());
  BagFrameSource bag(Bag("micro").string());
  ASSERT_EQ(bag.cameras().size(), folder.cameras().size());
  for (size_t c = 0; c < bag.cameras().size(); ++c) {
    const CameraIntrinsics &kb = bag.cameras()[c].camera.intrinsics(), &kf = folder.cameras()[c].camera.intrinsics();
    EXPECT_EQ(kb.fx, kf.fx);
    EXPECT_EQ(kb.cy, kf.cy);
    EXPECT_EQ(kb.coeffs, kf.coeffs);
    EXPECT_TRUE(bag.cameras()[c].T_B_C.Matrix().isApprox(folder.cameras()[c].T_B_C.Matrix(), 1e-9));
  }
  EXPECT_EQ(bag.imu_noise().accel_random_walk, folder.imu_noise().accel_random_walk);
  ExpectSameFrames(folder, bag);
}

TEST_F(BagFrameSourceTest, MonoTopicsGiveMonoFramesWithTheSameImu) {
  DKVINS_WRITE_BAG_OR_SKIP(Seq(), Bag("lz4"), "lz4");
  BagSourceOptions o = WithCalib();
  o.topics = {"/imu0", "/cam0/image_raw"};  // any order: types tell images from the IMU
  BagFrameSource bag(Bag("lz4").string(), o);
  EurocFrameSource folder(Seq().string());
  ASSERT_EQ(bag.cameras().size(), 1u);
  FrameInput a, b;
  int n = 0;
  while (folder.Next(&a) && bag.Next(&b)) {
    EXPECT_EQ(b.t, a.t);
    EXPECT_TRUE(b.right.empty());
    EXPECT_EQ(b.imu.size(), a.imu.size());
    ++n;
  }
  EXPECT_EQ(n, folder.size());
}

TEST_F(BagFrameSourceTest, RightCameraStoppingGivesMonoFramesWithBoundedWaiting) {
  DKVINS_WRITE_BAG_OR_SKIP(Seq(), Bag("cam1_stops"), "lz4", "mono8", "--cam1-frames 10");
  BagSourceOptions o = WithCalib();
  o.max_waiting_images = 4;
  BagFrameSource bag(Bag("cam1_stops").string(), o);
  EurocFrameSource folder(Seq().string());
  FrameInput a, b;
  int n = 0;
  while (folder.Next(&a)) {
    ASSERT_TRUE(bag.Next(&b)) << "frame " << n;
    EXPECT_EQ(b.t, a.t);
    EXPECT_EQ(b.right.empty(), n >= 10) << "frame " << n;
    EXPECT_EQ(b.imu.size(), a.imu.size()) << "frame " << n;
    ++n;
  }
  EXPECT_FALSE(bag.Next(&b));
}

TEST_F(BagFrameSourceTest, ZeroHeaderStampsFallBackToRecordTimes) {
  DKVINS_WRITE_BAG_OR_SKIP(Seq(), Bag("zero_stamps"), "lz4", "mono8", "--zero-header-stamps");
  EurocFrameSource folder(Seq().string());
  BagFrameSource bag(Bag("zero_stamps").string(), WithCalib());
  ExpectSameFrames(folder, bag);  // the tool's record times are the csv stamps
}

// A Kalibr camchain.yaml + imu.yaml with the folder's calibration, EuRoC's topic names and a
// camera-IMU time shift.
void WriteKalibrFiles(const fs::path& dir, const EurocFrameSource& folder, double timeshift_s) {
  std::ofstream cc(dir / "camchain.yaml");
  cc.precision(17);
  for (size_t c = 0; c < folder.cameras().size(); ++c) {
    const CameraCalibration& cal = folder.cameras()[c];
    const Mat4 T = cal.T_B_C.Inverse().Matrix();
    cc << "cam" << c << ":\n  T_cam_imu:\n";
    for (int r = 0; r < 4; ++r) cc << "  - [" << T(r, 0) << ", " << T(r, 1) << ", " << T(r, 2) << ", " << T(r, 3) << "]\n";
    const CameraIntrinsics& k = cal.camera.intrinsics();
    cc << "  camera_model: pinhole\n  distortion_model: radtan\n  distortion_coeffs: [" << k.coeffs[0] << ", "
       << k.coeffs[1] << ", " << k.coeffs[2] << ", " << k.coeffs[3] << "]\n  intrinsics: [" << k.fx << ", " << k.fy
       << ", " << k.cx << ", " << k.cy << "]\n  resolution: [" << k.width << ", " << k.height << "]\n"
       << "  rostopic: /cam" << c << "/image_raw\n  timeshift_cam_imu: " << timeshift_s << "\n";
  }
  const ImuNoise& n = folder.imu_noise();
  std::ofstream(dir / "imu.yaml") << std::setprecision(17) << "imu0:\n  accelerometer_noise_density: "
                                  << n.accel_noise_density << "\n  accelerometer_random_walk: " << n.accel_random_walk
                                  << "\n  gyroscope_noise_density: " << n.gyro_noise_density
                                  << "\n  gyroscope_random_walk: " << n.gyro_random_walk
                                  << "\n  rostopic: /imu0\n  update_rate: " << n.rate_hz << "\n";
}

TEST_F(BagFrameSourceTest, KalibrCalibrationGivesTheFoldersRigAndShiftsImagesOntoTheImuClock) {
  DKVINS_WRITE_BAG_OR_SKIP(Seq(), Bag("lz4"), "lz4");
  EurocFrameSource folder(Seq().string());
  constexpr double kShift = 0.004;
  WriteKalibrFiles(*dir_, folder, kShift);
  BagSourceOptions o;
  o.calib = (*dir_ / "camchain.yaml").string();
  o.imu_calib = (*dir_ / "imu.yaml").string();
  BagFrameSource bag(Bag("lz4").string(), o);  // topics from the files' rostopic keys
  ASSERT_EQ(bag.cameras().size(), 2u);
  for (size_t c = 0; c < 2; ++c) {
    EXPECT_TRUE(bag.cameras()[c].T_B_C.Matrix().isApprox(folder.cameras()[c].T_B_C.Matrix(), 1e-12));
    EXPECT_EQ(bag.cameras()[c].camera.intrinsics().fx, folder.cameras()[c].camera.intrinsics().fx);
    EXPECT_EQ(bag.cameras()[c].camera.intrinsics().coeffs, folder.cameras()[c].camera.intrinsics().coeffs);
  }
  EXPECT_EQ(bag.imu_noise().gyro_random_walk, folder.imu_noise().gyro_random_walk);
  FrameInput a, b;
  ASSERT_TRUE(folder.Next(&a) && bag.Next(&b));
  EXPECT_EQ(b.t, a.t + FromSeconds(kShift));
  ASSERT_FALSE(b.imu.empty());
  EXPECT_GT(b.imu.back().t, b.t);  // the window follows the shifted stamp
  EXPECT_LE(b.imu.back().t, b.t + kImuPastFrame);
  o.imu_calib.clear();
  std::string e;
  try {
    BagFrameSource s(Bag("lz4").string(), o);
  } catch (const ConfigError& err) {
    e = err.what();
  }
  EXPECT_NE(e.find("the bag has IMU topic /imu0: pass Kalibr's --imu imu.yaml with --calib"), std::string::npos) << e;
}

// `dkvins sim --layout rosbag`: the simulator's own bag (C++ writer, no python) with its Kalibr
// files gives the EuRoC folder's frames, IMU and rig.
TEST_F(BagFrameSourceTest, SimulatorsRosbagLayoutGivesTheFoldersFramesAndRig) {
  EurocFrameSource folder(Seq().string());
  BagFrameSource bag((SimBagDir() / "sim.bag").string(), SimBagCalib());
  ASSERT_EQ(bag.cameras().size(), 2u);
  for (size_t c = 0; c < 2; ++c) {
    EXPECT_TRUE(bag.cameras()[c].T_B_C.Matrix().isApprox(folder.cameras()[c].T_B_C.Matrix(), 1e-12));
    EXPECT_NEAR(bag.cameras()[c].camera.intrinsics().fx, folder.cameras()[c].camera.intrinsics().fx, 1e-9);
  }
  EXPECT_NEAR(bag.imu_noise().gyro_noise_density, folder.imu_noise().gyro_noise_density, 1e-15);
  ExpectSameFrames(folder, bag);
}

std::string ErrorOf(const std::function<void()>& f) { return test::ErrorOf<Error>(f); }

TEST_F(BagFrameSourceTest, WrongTopicsAndMissingCalibrationSayWhatToPass) {
  DKVINS_WRITE_BAG_OR_SKIP(Seq(), Bag("lz4"), "lz4");
  const std::string path = Bag("lz4").string();
  BagSourceOptions o;
  o.topics = {"/left/image_raw", "/imu0"};
  std::string e = ErrorOf([&] { BagFrameSource s(path, o); });
  EXPECT_NE(e.find("no topic '/left/image_raw'"), std::string::npos) << e;
  EXPECT_NE(e.find("/cam0/image_raw (sensor_msgs/Image)"), std::string::npos) << e;
  o.topics = {"/imu0"};
  e = ErrorOf([&] { BagFrameSource s(path, o); });
  EXPECT_NE(e.find("0 image topics given"), std::string::npos) << e;
  o = BagSourceOptions();
  o.calib = (*dir_ / "nowhere").string();
  e = ErrorOf([&] { BagFrameSource s(path, o); });
  EXPECT_NE(e.find("--calib " + o.calib + ": not found"), std::string::npos) << e;
  fs::create_directories(*dir_ / "calib_no_imu/cam0");
  fs::create_directories(*dir_ / "calib_no_imu/cam1");
  fs::copy_file(Seq() / "mav0/cam0/sensor.yaml", *dir_ / "calib_no_imu/cam0/sensor.yaml", fs::copy_options::overwrite_existing);
  fs::copy_file(Seq() / "mav0/cam1/sensor.yaml", *dir_ / "calib_no_imu/cam1/sensor.yaml", fs::copy_options::overwrite_existing);
  o.calib = (*dir_ / "calib_no_imu").string();
  e = ErrorOf([&] { BagFrameSource s(path, o); });
  EXPECT_NE(e.find("imu0/sensor.yaml (the bag has an IMU topic)"), std::string::npos) << e;
  BagRigDescription rig;
  rig.bag_path = "my.bag";
  rig.num_cameras = 2;
  rig.has_imu = true;
  rig.image_width = 640;
  rig.image_height = 480;
  e = ErrorOf([&] { LoadBagRigCalibration("", "", rig); });
  EXPECT_NE(e.find("my.bag: bags carry no calibration and this is not an EuRoC bag"), std::string::npos) << e;
  EXPECT_NE(e.find("pass --calib DIR, a folder with cam0/sensor.yaml, cam1/sensor.yaml, imu0/sensor.yaml"),
            std::string::npos) << e;
}

}  // namespace
}  // namespace dkvins::pipeline
