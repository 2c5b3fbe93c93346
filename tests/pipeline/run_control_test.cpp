// Early stops of a run (issue 23) and real-time playback (issue 14), in-process on a short
// feature-level simulation.
#include <gtest/gtest.h>

#include <csignal>
#include <thread>

#include "core/error.h"

#include "pipeline/realtime_pacer.h"
#include "pipeline/run_control.h"
#include "pipeline/vio_runner.h"
#include "sim/feature_sim.h"

namespace dkvins::pipeline {
namespace {

using pipeline::RunControl;
using pipeline::StopReason;

TEST(RunControl, SignalTokenStopsBeforeTheNextRead) {
  StopToken token;
  RunControl c({&token, 0.0, -1.0}, -1);
  EXPECT_FALSE(c.StopBeforeRead(0));
  token.RequestStop(SIGINT);
  token.RequestStop(SIGTERM);  // the first request wins
  EXPECT_TRUE(c.StopBeforeRead(1));
  EXPECT_EQ(c.reason(), StopReason::kSignal);
  EXPECT_EQ(c.signal(), SIGINT);
  EXPECT_TRUE(c.interrupted());
}

TEST(RunControl, MaxSecondsIsWallClock) {
  RunControl c({nullptr, 0.05, -1.0}, -1);
  c.Start();
  EXPECT_FALSE(c.StopBeforeRead(0));
  std::this_thread::sleep_for(std::chrono::milliseconds(60));
  EXPECT_TRUE(c.StopBeforeRead(1));
  EXPECT_EQ(c.reason(), StopReason::kMaxSeconds);
  EXPECT_TRUE(c.interrupted());
  EXPECT_EQ(c.signal(), 0);
}

TEST(RunControl, UntilCountsFromTheFirstFrameAndIsADataBound) {
  RunControl c({nullptr, 0.0, 1.0}, -1);
  const Timestamp t0 = 1'403'636'580'838'560'000LL;
  EXPECT_FALSE(c.StopAt(t0));
  EXPECT_FALSE(c.StopAt(t0 + 1'000'000'000LL));  // exactly T: kept
  EXPECT_TRUE(c.StopAt(t0 + 1'000'000'001LL));
  EXPECT_EQ(c.reason(), StopReason::kUntil);
  EXPECT_FALSE(c.interrupted());
}

TEST(RunControl, MaxFrames) {
  RunControl c({}, 3);
  EXPECT_FALSE(c.StopBeforeRead(2));
  EXPECT_TRUE(c.StopBeforeRead(3));
  EXPECT_EQ(c.reason(), StopReason::kMaxFrames);
  EXPECT_EQ(pipeline::ToString(c.reason()), "max_frames");
}

TEST(RealtimePacer, WaitsForTheDatasetClockAndDropsWhenBehind) {
  pipeline::RealtimePacer p(1.0);  // frames every 50 ms
  const Timestamp dt = 50'000'000;
  const auto start = std::chrono::steady_clock::now();
  EXPECT_TRUE(p.Admit(0, nullptr));
  EXPECT_TRUE(p.Admit(dt, nullptr));
  EXPECT_GE(std::chrono::steady_clock::now() - start, std::chrono::milliseconds(49));  // waited for frame 1
  std::this_thread::sleep_for(std::chrono::milliseconds(200));                         // the system stalls
  EXPECT_FALSE(p.Admit(2 * dt, nullptr)) << "frame 3 is already due: frame 2 is dropped";
}

sim::FeatureSequence Sequence(double duration_s) {
  sim::SimOptions so;
  so.duration_s = duration_s;
  so.seed = 3;
  so.num_landmarks = 400;
  so.progress = false;
  return sim::SimulateFeatures(so);
}

TEST(RealtimePlayback, PacesAtTheDatasetClockAndReportsLatency) {
  const sim::FeatureSequence seq = Sequence(4.0);
  pipeline::FeatureFrameSource source(seq.frames, seq.imu, seq.cameras, seq.noise);
  pipeline::RunOptions ro;
  ro.realtime_rate = 8.0;  // 4 s of data in 0.5 s
  const pipeline::RunResult r = pipeline::RunVio(source, pipeline::SystemConfig(), ro);
  const double data_s = ToSeconds(seq.frames.back().t - seq.frames.front().t);
  const nlohmann::json stats = pipeline::ToJson(r.stats);  // as stats.json has it
  EXPECT_GE(stats["wall_time_s"].get<double>(), 0.95 * data_s / 8.0) << "frames were fed faster than the clock";
  ASSERT_TRUE(stats.contains("realtime")) << stats.dump(2);
  const auto& rt = stats["realtime"];
  EXPECT_EQ(rt["rate"].get<double>(), 8.0);
  EXPECT_EQ(rt["latency"]["count"].get<int>(), r.stats.frames_with_estimate);
  EXPECT_GT(rt["latency"]["median_ms"].get<double>(), 0.0);
  EXPECT_EQ(r.stats.counters.frames, static_cast<int>(seq.frames.size()));  // dropped frames are counted too
}

TEST(RealtimePlayback, DropsFramesWhenTheSystemIsBehind) {
  const sim::FeatureSequence seq = Sequence(3.0);
  pipeline::FeatureFrameSource source(seq.frames, seq.imu, seq.cameras, seq.noise);
  pipeline::RunOptions ro;
  ro.realtime_rate = 1000.0;  // 60 frames in 3 ms: no estimator keeps up
  const pipeline::RunResult r = pipeline::RunVio(source, pipeline::SystemConfig(), ro);
  const int dropped = r.stats.counters.realtime_dropped;
  EXPECT_GT(dropped, 0) << pipeline::ToJson(r.stats).dump(2);
  EXPECT_EQ(pipeline::ToJson(r.stats)["realtime"]["frames_dropped"].get<int>(), dropped);
  EXPECT_LE(r.stats.frames_with_estimate, r.stats.counters.frames - dropped);
}

TEST(RealtimePlayback, IsNotDeterministic) {
  const sim::FeatureSequence seq = Sequence(4.0);
  pipeline::FeatureFrameSource source(seq.frames, seq.imu, seq.cameras, seq.noise);
  pipeline::RunOptions ro;
  ro.realtime_rate = 1.0;
  ro.deterministic = true;
  EXPECT_THROW(pipeline::RunVio(source, pipeline::SystemConfig(), ro), ConfigError);
}

}  // namespace
}  // namespace dkvins::pipeline
