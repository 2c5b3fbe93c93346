// The runner's per-frame timing: one entry per frame read, tracking and estimator time of the same
// frame side by side, skipped frames included (with no tracking time), in both runner modes; the
// per-frame totals summarize the processed frames only.
#include <gtest/gtest.h>

#include <set>

#include "pipeline/frame_source.h"
#include "pipeline/vio_runner.h"
#include "sim/feature_sim.h"

namespace dkvins::pipeline {
namespace {

// Feature frames where the listed frame indices arrive unreadable (skip = true), as an image
// source reports a corrupt PNG.
class SkippingSource : public pipeline::FrameSource {
 public:
  SkippingSource(const sim::FeatureSequence& seq, std::set<int> skip)
      : inner_(seq.frames, seq.imu, seq.cameras, seq.noise), skip_(std::move(skip)) {}
  bool Next(pipeline::FrameInput* out) override {
    if (!inner_.Next(out)) return false;
    if (skip_.count(index_++)) {
      out->skip = true;
      out->features = FeatureFrame();
    }
    return true;
  }
  int size() const override { return inner_.size(); }
  const std::vector<CameraCalibration>& cameras() const override { return inner_.cameras(); }
  const ImuNoise& imu_noise() const override { return inner_.imu_noise(); }
  bool has_imu() const override { return inner_.has_imu(); }

 private:
  pipeline::FeatureFrameSource inner_;
  std::set<int> skip_;
  int index_ = 0;
};

sim::FeatureSequence Sequence() {
  sim::SimOptions so;
  so.duration_s = 3.0;
  so.seed = 5;
  so.num_landmarks = 400;
  so.progress = false;
  return sim::SimulateFeatures(so);
}

void ExpectAlignedTiming(bool deterministic) {
  const sim::FeatureSequence seq = Sequence();
  const int n = static_cast<int>(seq.frames.size());
  const std::set<int> skipped = {30, n - 1};  // one inside, and the last frame
  SkippingSource source(seq, skipped);
  pipeline::RunOptions ro;
  ro.deterministic = deterministic;
  const pipeline::RunResult r = pipeline::RunVio(source, pipeline::SystemConfig(), ro);

  ASSERT_EQ(static_cast<int>(r.frame_timing.size()), n);
  for (int i = 0; i < n; ++i) {
    const auto& f = r.frame_timing[i];
    EXPECT_EQ(f.t, seq.frames[i].t) << "frame " << i;
    EXPECT_EQ(f.tracked, skipped.count(i) == 0) << "frame " << i;
    if (!f.tracked) {
      EXPECT_EQ(f.tracking_ms, 0.0) << "frame " << i;
    }
    EXPECT_GE(f.estimator_ms, 0.0);
  }
  const nlohmann::json stats = pipeline::ToJson(r.stats);  // as stats.json has it
  const auto& timing = stats["timing"];
  EXPECT_EQ(stats["frames_skipped"].get<int>(), 2);
  EXPECT_EQ(timing["total_per_frame"]["count"].get<int>(), n - 2) << "totals are of the processed frames";
  EXPECT_EQ(timing["estimator_per_frame"]["count"].get<int>(), n) << "the estimator sees every frame's IMU";
  EXPECT_EQ(timing["tracking"]["count"].get<int>(), n - 2) << "tracking is summarized over tracked frames";
  EXPECT_EQ(stats["last_frame_t_ns"].get<Timestamp>(), seq.frames.back().t) << "the skipped last frame was read last";
}

TEST(VioRunnerTiming, DeterministicRunAlignsTrackingAndEstimatorTimePerFrame) { ExpectAlignedTiming(true); }
TEST(VioRunnerTiming, ThreadedRunAlignsTrackingAndEstimatorTimePerFrame) { ExpectAlignedTiming(false); }

}  // namespace
}  // namespace dkvins::pipeline
