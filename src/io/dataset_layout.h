// Which reader a `--dataset` path needs, decided from what the path holds (never from its name),
// and where the calibration files of the layouts that ship them lie.
//
//   rosbag             a *.bag file (or one starting with "#ROSBAG")
//   rosbag2            a *.db3 file, or a folder with metadata.yaml or a *.db3 (rosbag2, sqlite3)
//   feature_track_csv  a .csv file (EqVIO feature-track log)
//   uzhfpv             a folder with left_images.txt and imu.txt (UZH-FPV drone racing)
//   feature_sim        mav0/features0/data.csv and no mav0/cam0/data.csv (`dkvins sim --features-only`)
//   tumvi              an ASL folder with mav0/mocap0/data.csv or dso/camchain.yaml (TUM-VI)
//   euroc_asl          any other folder (EuRoC ASL: mav0/cam0, ...)
#pragma once
#include <string>

namespace dkvins::io {

enum class DatasetLayout { kEurocAsl, kTumvi, kUzhfpv, kFeatureSim, kFeatureTrackCsv, kRosbag, kRosbag2 };

DatasetLayout DetectDatasetLayout(const std::string& path);
// "euroc_asl", "tumvi", "uzhfpv", "feature_sim", "feature_track_csv", "rosbag", "rosbag2" (stats.json run.dataset_layout).
std::string ToString(DatasetLayout layout);

// The Kalibr files a dataset folder carries; "" where absent.
struct LayoutCalibrationFiles {
  std::string camchain;  // Kalibr camchain.yaml
  std::string imu;       // Kalibr imu.yaml
};

// TUM-VI: dso/camchain.yaml and dso/imu_config.yaml next to mav0/ (`path` is the folder holding
// mav0/, or mav0/ itself).
// UZH-FPV: the one camchain*.yaml and the one imu*.yaml in the folder (the dataset's
// calibration archive unpacked into the sequence folder). Throws DataError naming the folder
// when it holds several candidates of one kind.
LayoutCalibrationFiles FindLayoutCalibration(const std::string& path, DatasetLayout layout);

}  // namespace dkvins::io
