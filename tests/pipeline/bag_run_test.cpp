// A deterministic run on a bag (ROS 1, rosbag2) written from a simulated EuRoC folder gives the
// folder's trajectory bit for bit (the frames themselves are compared in bag_frame_source_test.cpp).
#include <gtest/gtest.h>

#include "bag_sequence_fixture.h"
#include "pipeline/system_config.h"
#include "pipeline/vio_runner.h"
#include "support/bag_writer.h"
#include "support/test_paths.h"

namespace dkvins::pipeline {
namespace {

using BagRun = test::BagSequenceFixture;

// Runs the shipped stereo_imu config deterministically on the folder and on `bag`: the same poses.
void ExpectTheFoldersTrajectory(FrameSource& folder, FrameSource& bag) {
  const auto config = SystemConfig::LoadFile((test::SourceDir() / "configs/euroc/stereo_imu.yaml").string());
  RunOptions ro;
  ro.deterministic = true;
  const RunResult a = RunVio(folder, config, ro);
  const RunResult b = RunVio(bag, config, ro);
  ASSERT_GE(a.trajectory.size(), 55u);
  ASSERT_EQ(b.trajectory.size(), a.trajectory.size());
  for (size_t i = 0; i < a.trajectory.size(); ++i) {
    EXPECT_EQ(b.trajectory[i].t, a.trajectory[i].t);
    EXPECT_EQ(b.trajectory[i].T_W_B.t(), a.trajectory[i].T_W_B.t()) << "pose " << i;
    EXPECT_EQ(b.trajectory[i].T_W_B.so3().coeffs(), a.trajectory[i].T_W_B.so3().coeffs());
  }
}

TEST_F(BagRun, DeterministicRunOnTheBagWritesTheFoldersTrajectory) {
  DKVINS_WRITE_BAG_OR_SKIP(Seq(), Bag("lz4"), "lz4");
  BagFrameSource bag(Bag("lz4").string(), WithCalib());
  EurocFrameSource folder(Seq().string());
  ExpectTheFoldersTrajectory(folder, bag);
}

// The same for a rosbag2 bag (sqlite3, CDR, raw mono8 images) of the same folder.
TEST_F(BagRun, DeterministicRunOnTheRosbag2WritesTheFoldersTrajectory) {
  const auto dir = Bag("mono8").replace_extension(".rosbag2");
  DKVINS_WRITE_ROSBAG2_OR_SKIP(Seq(), dir, "mono8");
  BagFrameSource bag(dir.string(), WithCalib());
  EurocFrameSource folder(Seq().string());
  ExpectTheFoldersTrajectory(folder, bag);
}

// The simulator's own bag (`dkvins sim --layout rosbag`) with its Kalibr files; the folder is
// read with the same files (--calib), as their 17 digits differ from sensor.yaml's 12 in the last
// digits of the trajectory.
TEST_F(BagRun, DeterministicRunOnTheSimulatorsBagWritesTheFoldersTrajectory) {
  BagFrameSource bag((SimBagDir() / "sim.bag").string(), SimBagCalib());
  const std::unique_ptr<FrameSource> folder = OpenFrameSource(Seq().string(), SimBagCalib());
  ExpectTheFoldersTrajectory(*folder, bag);
}

}  // namespace
}  // namespace dkvins::pipeline
