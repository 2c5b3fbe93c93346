// io/uzhfpv_dataset: UZH-FPV's text tables with and without the id column, exact second ->
// nanosecond stamps, the column order of imu.txt and groundtruth.txt, the Kalibr time shift, and
// damaged rows dropped with a warning naming file and line; missing essentials are errors.
#include "io/uzhfpv_dataset.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "support/error_text.h"
#include "support/test_paths.h"

namespace dkvins::io {
namespace {
namespace fs = std::filesystem;
using test::WriteFile;

EurocReadOptions Calibrated(int cameras) {
  EurocReadOptions o;
  for (int i = 0; i < cameras; ++i) o.cameras.push_back(CameraCalibration{});
  o.has_imu_noise = true;
  return o;
}

// A sequence of three stereo frames at 30 Hz; `id` adds UZH-FPV's leading id column.
fs::path WriteSequence(bool id) {
  const fs::path dir = test::ScratchDir();
  fs::create_directories(dir / "img");
  const char* stamps[3] = {"1540821844.894571", "1540821844.927904", "1540821844.961238"};
  std::string left = id ? "# id timestamp image_name\n" : "# timestamp image_name\n", right = left;
  for (int k = 0; k < 3; ++k) {
    const std::string p = id ? std::to_string(k) + " " : "";
    for (int c = 0; c < 2; ++c) WriteFile(dir / "img" / ("image_" + std::to_string(c) + "_" + std::to_string(k) + ".png"), "x");
    left += p + stamps[k] + " img/image_0_" + std::to_string(k) + ".png\n";
    right += p + stamps[k] + " img/image_1_" + std::to_string(k) + ".png\n";
  }
  WriteFile(dir / "left_images.txt", left);
  WriteFile(dir / "right_images.txt", right);
  std::string imu = id ? "# id timestamp ang_vel_x ang_vel_y ang_vel_z lin_acc_x lin_acc_y lin_acc_z\n" : "";
  for (int k = 0; k < 40; ++k)
    imu += (id ? std::to_string(k) + " " : "") + "1540821844." + std::to_string(880000 + 2000 * k) +
           " 0.1 -0.2 0.3 1.5 -2.5 9.5\n";
  WriteFile(dir / "imu.txt", imu);
  WriteFile(dir / "groundtruth.txt", std::string(id ? "# id timestamp tx ty tz qx qy qz qw\n0 " : "") +
                                         "1540821844.9 1.0 2.0 3.0 0 0 0.70710678118654757 0.70710678118654757\n");
  return dir;
}

TEST(UzhfpvDataset, TablesWithIdColumnGiveExactStampsStereoPairsImuAndGroundTruth) {
  const fs::path dir = WriteSequence(true);
  const EurocDataset ds = OpenUzhfpvDataset(dir.string(), Calibrated(2));
  ASSERT_EQ(ds.frames().size(), 3u);
  EXPECT_EQ(ds.NumStereoPairs(), 3);
  EXPECT_EQ(ds.frames()[0].t, 1540821844894571000);
  EXPECT_EQ(ds.frames()[2].t, 1540821844961238000);
  EXPECT_EQ(fs::path(ds.frames()[1].right_path).filename(), "image_1_1.png");
  ASSERT_EQ(ds.imu().size(), 40u);
  EXPECT_EQ(ds.imu()[1].t, 1540821844882000000);
  EXPECT_EQ(ds.imu()[0].gyro, Vec3(0.1, -0.2, 0.3));   // ang_vel first
  EXPECT_EQ(ds.imu()[0].accel, Vec3(1.5, -2.5, 9.5));  // then lin_acc
  ASSERT_EQ(ds.ground_truth().size(), 1u);
  EXPECT_EQ(ds.ground_truth()[0].T_W_B.t(), Vec3(1, 2, 3));
  // qx qy qz qw: a +90 deg rotation about z maps x to y.
  EXPECT_NEAR((ds.ground_truth()[0].T_W_B.so3() * Vec3(1, 0, 0) - Vec3(0, 1, 0)).norm(), 0.0, 1e-12);
  EXPECT_EQ(ds.diagnostics().NumWarnings(), 0);
}

TEST(UzhfpvDataset, TablesWithoutIdColumnReadTheSame) {
  const EurocDataset with = OpenUzhfpvDataset(WriteSequence(true).string(), Calibrated(2));
  const EurocDataset without = OpenUzhfpvDataset(WriteSequence(false).string(), Calibrated(2));
  ASSERT_EQ(without.frames().size(), with.frames().size());
  EXPECT_EQ(without.frames()[2].t, with.frames()[2].t);
  ASSERT_EQ(without.imu().size(), with.imu().size());
  EXPECT_EQ(without.imu()[5].t, with.imu()[5].t);
  ASSERT_EQ(without.ground_truth().size(), 1u);
  EXPECT_EQ(without.ground_truth()[0].t, with.ground_truth()[0].t);
  EXPECT_EQ(without.diagnostics().NumWarnings(), 0);
}

TEST(UzhfpvDataset, KalibrTimeShiftMovesImageStampsOntoTheImuClock) {
  EurocReadOptions o = Calibrated(2);
  o.cam_time_shift_ns = -16684572;  // UZH-FPV indoor's timeshift_cam_imu
  const EurocDataset ds = OpenUzhfpvDataset(WriteSequence(true).string(), o);
  EXPECT_EQ(ds.frames()[0].t, 1540821844894571000 - 16684572);
  EXPECT_EQ(ds.NumStereoPairs(), 3);
}

TEST(UzhfpvDataset, OneCameraCalibratedReadsMono) {
  const EurocDataset ds = OpenUzhfpvDataset(WriteSequence(true).string(), Calibrated(1));
  EXPECT_EQ(ds.cameras().size(), 1u);
  EXPECT_EQ(ds.NumStereoPairs(), 0);
  EXPECT_EQ(ds.frames().size(), 3u);
}

TEST(UzhfpvDataset, DamagedRowsAreDroppedWithAWarningNamingFileAndLine) {
  const fs::path dir = WriteSequence(true);
  WriteFile(dir / "imu.txt",
            "# id timestamp ang_vel_x ang_vel_y ang_vel_z lin_acc_x lin_acc_y lin_acc_z\n"
            "0 1540821844.880 0.1 0.2 0.3 1 2 9\n"
            "1 1540821844.885 0.1 0.2 abc 1 2 9\n"  // line 3: not a number
            "2 1540821844.887 0.1 0.2 0.3 1 2\n"    // line 4: a column short
            "3 1540821844.890 0.1 0.2 0.3 1 2 9\n"
            "4 1540821844.889 0.1 0.2 0.3 1 2 9\n"  // line 6: goes back in time
            "5 1540821844.895 0.1 0.2 nan 1 2 9\n"  // line 7: not finite
            "6 1540821844.900 0.1 0.2 0.3 1 2 9\n");
  WriteFile(dir / "left_images.txt",
            "# id timestamp image_name\n0 1540821844.894571 img/image_0_0.png\n1 1540821844.927904 img/missing.png\n"
            "2 x1540821844.961238 img/image_0_2.png\n");
  const EurocDataset ds = OpenUzhfpvDataset(dir.string(), Calibrated(2));
  EXPECT_EQ(ds.imu().size(), 3u);
  EXPECT_EQ(ds.frames().size(), 1u);
  const std::string imu = (dir / "imu.txt").string(), left = (dir / "left_images.txt").string();
  std::string all;
  for (const Diagnostic& d : ds.diagnostics().items()) all += d.ToString() + "\n";
  for (const std::string& expected :
       {imu + ":3: warning: 'abc' is not a number", imu + ":4: warning: expected 8 columns (id timestamp ang_vel_x",
        imu + ":6: warning: timestamp 1540821844889000000 is before previous", imu + ":7: warning: 'nan' is not finite",
        left + ":3: warning: image file", left + ":4: warning: timestamp 'x1540821844.961238' is not a number"})
    EXPECT_NE(all.find(expected), std::string::npos) << "missing '" << expected << "' in\n" << all;
}

TEST(UzhfpvDataset, MissingOrEmptyEssentialsAreErrorsNamingTheFile) {
  const fs::path dir = WriteSequence(true);
  WriteFile(dir / "imu.txt", "# id timestamp ang_vel_x ang_vel_y ang_vel_z lin_acc_x lin_acc_y lin_acc_z\n");
  EXPECT_EQ(test::ErrorOf<DataError>([&] { OpenUzhfpvDataset(dir.string(), Calibrated(2)); }),
            (dir / "imu.txt").string() + ": no usable IMU rows");
  fs::remove(dir / "left_images.txt");
  EXPECT_EQ(test::ErrorOf<DataError>([&] { OpenUzhfpvDataset(dir.string(), Calibrated(2)); }),
            (dir / "left_images.txt").string() + ": missing (expected a UZH-FPV sequence)");
  EXPECT_NE(test::ErrorOf<ConfigError>([&] { OpenUzhfpvDataset(dir.string(), EurocReadOptions{}); }).find("needs a calibration"),
            std::string::npos);
}

}  // namespace
}  // namespace dkvins::io
