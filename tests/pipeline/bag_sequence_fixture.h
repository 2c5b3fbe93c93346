// The fixture of the bag tests: one 3 s simulated EuRoC sequence per test executable, bags
// written from it by python3-rosbag (support/bag_writer.h) and by the simulator itself
// (sim/layout_writers.h, rosbag layout), and a frame-by-frame comparison.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include <opencv2/core.hpp>

#include "pipeline/bag_frame_source.h"
#include "pipeline/frame_source.h"
#include "sim/euroc_writer.h"
#include "sim/layout_writers.h"
#include "sim/sim_options.h"
#include "support/shared_product.h"

namespace dkvins::test {
namespace fs = std::filesystem;
using pipeline::BagFrameSource;
using pipeline::BagSourceOptions;
using pipeline::EurocFrameSource;
using pipeline::FrameInput;
using pipeline::FrameSource;

class BagSequenceFixture : public ::testing::Test {
 protected:
  // One 3 s simulated sequence for the whole suite (rendering is the slow part).
  static void SetUpTestSuite() {
    // One sequence for the suite, made by the first of the test processes (ctest runs each alone).
    dir_ = new fs::path(test::SharedProduct("BagFrameSourceTest", "data", [](const fs::path& dir) {
      sim::WriteEurocSequence(SequenceOptions(), (dir / "seq").string());
      // The same sequence as the simulator's own bag (`dkvins sim --layout rosbag`, io/rosbag/bag_writer.h).
      sim::WriteRosbagSequence(SequenceOptions(), (dir / "sim_rosbag").string());
    }));
  }
  static sim::SimOptions SequenceOptions() {
    sim::SimOptions so;
    so.trajectory = sim::TrajectoryKind::kEasy;
    so.duration_s = 3.0;
    so.seed = 2;
    so.progress = false;
    return so;
  }
  static void TearDownTestSuite() { delete dir_; }
  static fs::path SimBagDir() { return *dir_ / "sim_rosbag"; }
  static BagSourceOptions SimBagCalib() {
    BagSourceOptions o;
    o.calib = (SimBagDir() / "camchain.yaml").string();
    o.imu_calib = (SimBagDir() / "imu.yaml").string();
    return o;
  }
  static fs::path Seq() { return *dir_ / "seq"; }
  static fs::path Bag(const std::string& name) { return *dir_ / (name + ".bag"); }

  static BagSourceOptions WithCalib() {
    BagSourceOptions o;
    o.calib = (Seq() / "mav0").string();
    return o;
  }

  static void ExpectSameFrames(FrameSource& folder, FrameSource& bag) {
    ASSERT_EQ(bag.size(), folder.size());
    ASSERT_EQ(bag.cameras().size(), folder.cameras().size());
    FrameInput a, b;
    int n = 0;
    while (folder.Next(&a)) {
      ASSERT_TRUE(bag.Next(&b)) << "bag ended after " << n << " frames";
      ASSERT_EQ(b.t, a.t) << "frame " << n;
      EXPECT_EQ(b.skip, a.skip);
      ASSERT_EQ(b.left.size(), a.left.size());
      ASSERT_EQ(b.right.size(), a.right.size());
      EXPECT_EQ(cv::norm(a.left, b.left, cv::NORM_INF), 0.0) << "frame " << n;
      EXPECT_EQ(cv::norm(a.right, b.right, cv::NORM_INF), 0.0) << "frame " << n;
      ASSERT_EQ(b.imu.size(), a.imu.size()) << "frame " << n;
      for (size_t i = 0; i < a.imu.size(); ++i) {
        EXPECT_EQ(b.imu[i].t, a.imu[i].t);
        EXPECT_EQ(b.imu[i].gyro, a.imu[i].gyro);
        EXPECT_EQ(b.imu[i].accel, a.imu[i].accel);
      }
      ++n;
    }
    EXPECT_FALSE(bag.Next(&b));
    EXPECT_EQ(n, folder.size());
  }

  static inline fs::path* dir_ = nullptr;
};

}  // namespace dkvins::test
