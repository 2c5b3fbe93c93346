// io/dataset_layout: the layout is read from what a folder holds, not from its name; the
// calibration files TUM-VI (dso/) and UZH-FPV (camchain*.yaml, imu*.yaml) ship are found; the
// ground truth of both is read (TUM-VI's mocap0 by the ASL reader, UZH-FPV's groundtruth.txt by
// the trajectory reader `dkvins eval` uses); Kalibr IMU files with the keys at the top level.
#include "io/dataset_layout.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "io/euroc_dataset.h"
#include "io/kalibr_yaml.h"
#include "io/trajectory_io.h"
#include "support/error_text.h"
#include "support/test_paths.h"

namespace dkvins::io {
namespace {
namespace fs = std::filesystem;
using test::WriteFile;

void Touch(const fs::path& p) {
  fs::create_directories(p.parent_path());
  WriteFile(p, "");
}

TEST(DatasetLayout, DetectedFromFolderContentsNotNames) {
  const fs::path root = test::ScratchDir();
  // An EuRoC-looking name holding UZH-FPV tables, a "dataset-room1_512_16" holding a plain ASL folder.
  Touch(root / "V1_01_easy/left_images.txt");
  Touch(root / "V1_01_easy/imu.txt");
  Touch(root / "dataset-room1_512_16/mav0/cam0/data.csv");
  Touch(root / "dataset-room1_512_16/mav0/state_groundtruth_estimate0/data.csv");
  Touch(root / "mine/mav0/cam0/data.csv");
  Touch(root / "mine/mav0/mocap0/data.csv");
  Touch(root / "calib_only/mav0/cam0/data.csv");
  Touch(root / "calib_only/dso/camchain.yaml");
  Touch(root / "features/mav0/features0/data.csv");
  Touch(root / "tracks.csv");
  EXPECT_EQ(DetectDatasetLayout((root / "V1_01_easy").string()), DatasetLayout::kUzhfpv);
  EXPECT_EQ(DetectDatasetLayout((root / "dataset-room1_512_16").string()), DatasetLayout::kEurocAsl);
  EXPECT_EQ(DetectDatasetLayout((root / "mine").string()), DatasetLayout::kTumvi);
  EXPECT_EQ(DetectDatasetLayout((root / "mine/mav0").string()), DatasetLayout::kTumvi);
  EXPECT_EQ(DetectDatasetLayout((root / "calib_only/").string()), DatasetLayout::kTumvi);
  EXPECT_EQ(DetectDatasetLayout((root / "calib_only/mav0").string()), DatasetLayout::kTumvi);
  EXPECT_EQ(DetectDatasetLayout((root / "features").string()), DatasetLayout::kFeatureSim);
  EXPECT_EQ(DetectDatasetLayout((root / "tracks.csv").string()), DatasetLayout::kFeatureTrackCsv);
  EXPECT_EQ(ToString(DatasetLayout::kTumvi), "tumvi");
  EXPECT_EQ(ToString(DatasetLayout::kUzhfpv), "uzhfpv");
}

TEST(DatasetLayout, FindsTheCalibrationFilesEachLayoutShips) {
  const fs::path root = test::ScratchDir();
  Touch(root / "tumvi/mav0/cam0/data.csv");
  Touch(root / "tumvi/dso/camchain.yaml");
  Touch(root / "tumvi/dso/imu_config.yaml");
  const LayoutCalibrationFiles t = FindLayoutCalibration((root / "tumvi/mav0").string(), DatasetLayout::kTumvi);
  EXPECT_EQ(fs::path(t.camchain), root / "tumvi/dso/camchain.yaml");
  EXPECT_EQ(fs::path(t.imu), root / "tumvi/dso/imu_config.yaml");
  Touch(root / "uzh/left_images.txt");
  Touch(root / "uzh/camchain-imucam-indoor_forward_calib.yaml");
  Touch(root / "uzh/imu-indoor_forward_calib.yaml");
  const LayoutCalibrationFiles u = FindLayoutCalibration((root / "uzh").string(), DatasetLayout::kUzhfpv);
  EXPECT_EQ(fs::path(u.camchain).filename(), "camchain-imucam-indoor_forward_calib.yaml");
  EXPECT_EQ(fs::path(u.imu).filename(), "imu-indoor_forward_calib.yaml");
  Touch(root / "uzh/camchain-other.yaml");
  const std::string err =
      test::ErrorOf<DataError>([&] { FindLayoutCalibration((root / "uzh").string(), DatasetLayout::kUzhfpv); });
  EXPECT_NE(err.find("several camchain*.yaml files"), std::string::npos) << err;
  EXPECT_TRUE(FindLayoutCalibration((root / "tumvi").string(), DatasetLayout::kEurocAsl).camchain.empty());
}

TEST(DatasetLayout, TumviMocapGroundTruthIsReadByTheAslReader) {
  const fs::path root = test::ScratchDir();
  fs::create_directories(root / "mav0/cam0/data");
  fs::create_directories(root / "mav0/mocap0");
  WriteFile(root / "mav0/cam0/data/1000.png", "x");
  WriteFile(root / "mav0/cam0/data.csv", "#timestamp [ns],filename\n1000,1000.png\n");
  WriteFile(root / "mav0/mocap0/data.csv",
            "#timestamp [ns],p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z []\n"
            "1520530308199447626,0.9,-1.6,1.2,0.7071067811865476,0,0,0.7071067811865476\n"
            "1520530308204447626,0.91,-1.6,1.2,0.7071067811865476,0,0,0.7071067811865476,7\n");  // 9 columns: dropped
  EurocReadOptions o;
  o.cameras = {CameraCalibration{}};
  const EurocDataset ds = EurocDataset::Open(root.string(), o);
  ASSERT_EQ(ds.ground_truth().size(), 1u);
  EXPECT_EQ(ds.ground_truth()[0].t, 1520530308199447626);
  EXPECT_EQ(ds.ground_truth()[0].T_W_B.t(), Vec3(0.9, -1.6, 1.2));
  EXPECT_EQ(ds.ground_truth()[0].v_W, Vec3::Zero());
  EXPECT_TRUE(ds.diagnostics().Contains("expected 8 columns, got 9"));
  // `dkvins eval --gt mav0/mocap0/data.csv` reads the same poses.
  EXPECT_EQ(ReadTrajectoryAuto((root / "mav0/mocap0/data.csv").string()).size(), 2u);
}

TEST(DatasetLayout, UzhfpvGroundTruthWithIdColumnIsATrajectoryForEval) {
  const fs::path root = test::ScratchDir();
  const std::string gt = WriteFile(root / "groundtruth.txt",
                                   "# id timestamp tx ty tz qx qy qz qw\n"
                                   "0 1540821844.894571 1.0 2.0 3.0 0 0 0 1\n"
                                   "1 1540821844.927904 1.5 2.0 3.0 0 0 0 1\n");
  const Trajectory t = ReadTrajectoryAuto(gt);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[0].t, 1540821844894571000);
  EXPECT_EQ(t[1].T_W_B.t(), Vec3(1.5, 2.0, 3.0));
  // Plain TUM lines (no id) still read as before.
  EXPECT_EQ(ReadTrajectoryAuto(WriteFile(root / "t.tum", "1.5 1 2 3 0 0 0 1\n"))[0].t, 1500000000);
}

TEST(DatasetLayout, KalibrImuWithKeysAtTheTopLevelAsTumviShipsIt) {
  const fs::path root = test::ScratchDir();
  const std::string path = WriteFile(root / "imu_config.yaml",
                                     "accelerometer_noise_density: 0.0028\naccelerometer_random_walk: 0.00086\n"
                                     "gyroscope_noise_density: 0.00016\ngyroscope_random_walk: 2.2e-05\n"
                                     "rostopic: /imu0\nupdate_rate: 200.0\n");
  const KalibrImu imu = ReadKalibrImu(path);
  EXPECT_DOUBLE_EQ(imu.noise.accel_random_walk, 0.00086);
  EXPECT_DOUBLE_EQ(imu.noise.rate_hz, 200.0);
  WriteFile(root / "bad.yaml", "accelerometer_noise_density: 0.0028\n");
  const std::string err = test::ErrorOf<ConfigError>([&] { ReadKalibrImu((root / "bad.yaml").string()); });
  EXPECT_NE(err.find("accelerometer_random_walk"), std::string::npos) << err;
}

}  // namespace
}  // namespace dkvins::io
