// The run configuration: shipped configs load, options round-trip, bad input is named.
#include <filesystem>

#include <gtest/gtest.h>

#include "pipeline/system_config.h"
#include "support/test_paths.h"

namespace dkvins::pipeline {
namespace {

TEST(SystemConfig, ShippedConfigsLoadWithTheirModes) {
  for (const std::string mode : {"stereo_imu", "mono_imu", "stereo"}) {
    const auto c = pipeline::SystemConfig::LoadFile((test::SourceDir() / "configs/euroc" / (mode + ".yaml")).string());
    EXPECT_EQ(backend::ToString(c.estimator.mode), mode);
    EXPECT_EQ(c.frontend.stereo, mode != "mono_imu");
    EXPECT_EQ(c.Check(), "");
    // Loop closure is on in the shipped configs; 6-DoF graph without IMU (roll/pitch unobservable).
    EXPECT_TRUE(c.loop.enabled);
    EXPECT_EQ(loop::ToString(c.loop.mode), mode == "stereo" ? "6dof" : "4dof");
  }
}

TEST(SystemConfig, RoundTripsThroughYaml) {
  pipeline::SystemConfig a;
  a.estimator.mode = backend::SensorMode::kMonoImu;
  a.estimator.window_size = 7;
  a.estimator.pixel_sigma = 0.1 + 0.2;
  a.estimator.preintegration.max_sample_gap_s = 0.02;
  a.frontend.max_features = 200;
  a.frontend.stereo = false;
  a.queue_capacity = 3;
  a.loop.enabled = true;
  a.loop.vocabulary = "voc.bin";
  a.loop.detector.min_inliers = 31;
  a.loop.mode = loop::PoseGraphMode::k6Dof;
  YAML::Node n;
  a.Save(n);
  pipeline::SystemConfig b;
  b.Load(ConfigNode::LoadString(ToYamlString(n), "round_trip.yaml"));
  EXPECT_TRUE(a.estimator == b.estimator);
  EXPECT_TRUE(a.frontend == b.frontend);
  EXPECT_EQ(a.queue_capacity, b.queue_capacity);
  EXPECT_EQ(b.loop.vocabulary, "voc.bin");
  EXPECT_EQ(b.loop.detector.min_inliers, 31);
  EXPECT_EQ(b.loop.mode, loop::PoseGraphMode::k6Dof);
  YAML::Node n2;
  b.Save(n2);
  EXPECT_EQ(ToYamlString(n), ToYamlString(n2));
}

TEST(SystemConfig, ErrorsNameFileKeyAndProblem) {
  auto expect_error = [](const std::string& yaml, const std::string& needle) {
    try {
      pipeline::SystemConfig c;
      c.Load(ConfigNode::LoadString(yaml, "cfg/run.yaml"));
      ADD_FAILURE() << "no error for: " << yaml;
    } catch (const ConfigError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("cfg/run.yaml"), std::string::npos) << msg;
      EXPECT_NE(msg.find(needle), std::string::npos) << msg;
    }
  };
  expect_error("estimator:\n  window_size: ten\n", "estimator.window_size");
  expect_error("estimator:\n  mode: stereo_lidar\n", "stereo_lidar");
  expect_error("estimator:\n  windw_size: 3\n", "windw_size");
  expect_error("estimator:\n  window_size: 1\n", "window_size");
  expect_error("frontend:\n  max_features: [1, 2]\n", "frontend.max_features");
  expect_error("queue_capacity: 0\n", "queue_capacity");
  expect_error("loop:\n  mode: 5dof\n", "loop.mode");
  expect_error("loop:\n  min_inliers: 2\n", "loop.min_inliers");
  expect_error("loop:\n  min_score: 2\n", "loop.min_score");
  expect_error("loop:\n  enabeld: true\n", "enabeld");
}

}  // namespace
}  // namespace dkvins::pipeline

namespace dkvins::pipeline {
namespace {
// Every config in configs/ loads, is valid and has loop closure on; a front-end whose own
// descriptors do not fit the default ORB vocabulary describes keyframes with ORB (or names its own
// vocabulary, which falls back to ORB when it was not built).
TEST(SystemConfig, EveryShippedConfigHasLoopClosureThatCanWork) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(test::SourceDir() / "configs/euroc")) {
    if (e.path().extension() != ".yaml") continue;
    ++n;
    SCOPED_TRACE(e.path().string());
    const auto c = pipeline::SystemConfig::LoadFile(e.path().string());
    EXPECT_EQ(c.Check(), "");
    EXPECT_TRUE(c.loop.enabled);
    if (c.frontend.tracker != "klt" && c.loop.vocabulary.empty()) {
      EXPECT_EQ(c.loop.descriptor, "orb");
    }
    if (!c.loop.vocabulary.empty()) {
      EXPECT_FALSE(std::filesystem::path(c.loop.vocabulary).is_absolute());
    }
  }
  EXPECT_EQ(n, 13);  // 11 sliding-window configs + stereo_imu_msckf, mono_imu_msckf
}
}  // namespace
}  // namespace dkvins::pipeline
