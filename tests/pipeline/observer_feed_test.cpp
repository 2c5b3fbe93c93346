// The runner's observer hook (pipeline/run_observer.h, observer_feed.h): an observer sees every
// estimated pose in order and the end of the run, and watching changes nothing in the results.
#include <gtest/gtest.h>

#include "pipeline/vio_runner.h"
#include "sim/feature_sim.h"

namespace dkvins::pipeline {
namespace {

struct RecordingObserver : pipeline::RunObserver {
  std::vector<pipeline::ObservedFrame> frames;
  int windows = 0, stats = 0, finished = 0;
  void OnFrame(const pipeline::ObservedFrame& f) override { frames.push_back(f); }
  void OnWindow(const pipeline::ObservedWindow&) override { ++windows; }
  void OnStats(const pipeline::ObservedStats& s) override {
    ++stats;
    EXPECT_GE(s.stage_ms.at("estimator"), 0.0);
  }
  void OnFinished(const Trajectory&) override { ++finished; }
};

pipeline::RunResult RunFeatureSim(pipeline::RunObserver* observer) {
  sim::SimOptions so;
  so.trajectory = sim::TrajectoryKind::kEasy;
  so.duration_s = 4;
  so.seed = 5;
  so.progress = false;
  so.num_landmarks = 400;
  const sim::FeatureSequence seq = sim::SimulateFeatures(so);
  pipeline::FeatureFrameSource source(seq.frames, seq.imu, seq.cameras, seq.noise);
  pipeline::SystemConfig config;
  config.estimator.mode = backend::SensorMode::kStereoImu;
  pipeline::RunOptions ro;
  ro.deterministic = true;
  ro.observer = observer;
  return pipeline::RunVio(source, config, ro);
}

TEST(ObserverFeed, ObserverSeesEveryPoseInOrderAndTheRunIsUnchanged) {
  RecordingObserver obs;
  const pipeline::RunResult watched = RunFeatureSim(&obs);
  const pipeline::RunResult plain = RunFeatureSim(nullptr);
  ASSERT_GT(watched.trajectory.size(), 20u);
  Trajectory seen;
  for (const auto& f : obs.frames) {
    EXPECT_FALSE(f.features.empty());
    if (f.T_W_B) seen.push_back({f.t, *f.T_W_B});
  }
  ASSERT_EQ(seen.size(), watched.trajectory.size());
  for (size_t i = 0; i < seen.size(); ++i) {
    EXPECT_EQ(seen[i].t, watched.trajectory[i].t);
    EXPECT_EQ(seen[i].T_W_B.t(), watched.trajectory[i].T_W_B.t());
  }
  for (size_t i = 1; i < obs.frames.size(); ++i) EXPECT_EQ(obs.frames[i].index, obs.frames[i - 1].index + 1);
  EXPECT_GE(obs.windows, 1);
  EXPECT_GE(obs.stats, 1);
  EXPECT_EQ(obs.finished, 1);
  ASSERT_EQ(plain.trajectory.size(), watched.trajectory.size());  // deterministic: watching changes nothing
  for (size_t i = 0; i < plain.trajectory.size(); ++i)
    EXPECT_EQ(plain.trajectory[i].T_W_B.t(), watched.trajectory[i].T_W_B.t());
}

}  // namespace
}  // namespace dkvins::pipeline
