// The Estimator on its own, fed by the feature-level simulation (known ground truth): the
// initialization state machine, the restart after an IMU gap, the window accessors and the
// options.
#include "backend/estimator.h"

#include <cmath>

#include <gtest/gtest.h>

#include "sim/feature_sim.h"
#include "support/feature_sequence_run.h"

namespace dkvins::backend {
namespace {

// Easy trajectory with a 1 s static start, 0.5 px pixel noise.
const sim::FeatureSequence& Sequence() {
  static const sim::FeatureSequence s = [] {
    sim::SimOptions o;
    o.trajectory = sim::TrajectoryKind::kEasy;
    o.duration_s = 5.0;
    o.num_landmarks = 600;
    o.pixel_noise_sigma = 0.5;
    o.seed = 3;
    o.progress = false;
    return sim::SimulateFeatures(o);
  }();
  return s;
}

// IMU samples in (t0, t1].
ImuSamples ImuBetween(const ImuSamples& imu, Timestamp t0, Timestamp t1) {
  ImuSamples out;
  for (const auto& m : imu)
    if (m.t > t0 && m.t <= t1) out.push_back(m);
  return out;
}

// Feeds frames [first, last) with the IMU since frame `imu_from` (-1: from the start).
void Feed(Estimator& e, const sim::FeatureSequence& s, int first, int last, int imu_from) {
  Timestamp prev = imu_from < 0 ? s.imu.front().t - 1 : s.frames[imu_from].t;
  for (int i = first; i < last; ++i) {
    e.ProcessFrame(s.frames[i], ImuBetween(s.imu, prev, s.frames[i].t));
    prev = s.frames[i].t;
  }
}

TEST(Estimator, StaticStartGoesFromWaitingToTrackingAndFollowsGroundTruth) {
  const auto& s = Sequence();
  Estimator e(test::IterationBoundedOptions(), s.cameras, s.noise);
  EXPECT_EQ(e.init_state(), InitState::kWaiting);
  EXPECT_FALSE(e.LatestPose());
  Feed(e, s, 0, 1, -1);
  EXPECT_EQ(e.init_state(), InitState::kWaiting);  // one frame: cannot tell whether the images move
  Feed(e, s, 1, 60, 0);
  ASSERT_EQ(e.init_state(), InitState::kTracking);
  EXPECT_EQ(e.stats().initializations, 1);
  EXPECT_EQ(e.stats().resets, 0);
  EXPECT_EQ(e.stats().init_method.rfind("static", 0), 0u) << e.stats().init_method;
  // Displacement since the first keyframe, in that keyframe's body frame (no alignment needed).
  const auto p = e.LatestPose();
  ASSERT_TRUE(p);
  const auto finished = e.TakeFinishedKeyframes();
  ASSERT_FALSE(finished.empty());
  const StampedPose& k0 = finished.front();
  const GroundTruthState* g0 = s.StateAt(k0.t);
  const GroundTruthState* g1 = s.StateAt(p->t);
  ASSERT_TRUE(g0 && g1);
  const Vec3 d_gt = g0->T_W_B.R().transpose() * (g1->T_W_B.t() - g0->T_W_B.t());
  const Vec3 d_est = k0.T_W_B.R().transpose() * (p->T_W_B.t() - k0.T_W_B.t());
  EXPECT_GT(d_gt.norm(), 0.5);  // the platform really moved
  EXPECT_LT((d_est - d_gt).norm(), 0.05) << d_est.transpose() << " vs " << d_gt.transpose();
}

TEST(Estimator, WindowKeyframeDataHasTheSameFramesAsWindowKeyframes) {
  const auto& s = Sequence();
  Estimator e(test::IterationBoundedOptions(), s.cameras, s.noise);
  e.EnableKeyframeData(true);
  Feed(e, s, 0, 50, -1);
  ASSERT_TRUE(e.initialized());
  const auto poses = e.WindowKeyframes();
  const auto data = e.WindowKeyframeData();
  ASSERT_EQ(poses.size(), data.size());
  for (size_t i = 0; i < poses.size(); ++i) {
    EXPECT_EQ(poses[i].t, data[i].t) << i;
    EXPECT_TRUE(poses[i].T_W_B.t().isApprox(data[i].T_W_B.t())) << i;
  }
  EXPECT_EQ(data.back().t, e.LatestPose()->t);
  EXPECT_FALSE(data.back().features.empty());
}

// After a stretch without IMU the estimator re-initializes from the newest frame that passed its
// checks (the last one before the gap), not from the one before it.
TEST(Estimator, ImuGapRestartsFromTheNewestGoodFrame) {
  const auto& s = Sequence();
  EstimatorOptions o = test::IterationBoundedOptions();
  Estimator e(o, s.cameras, s.noise);
  const int before_gap = 50;  // moving at ~0.7 m/s by then
  Feed(e, s, 0, before_gap + 1, -1);
  ASSERT_TRUE(e.initialized());
  const StampedPose last_good = *e.LatestPose();
  // The test needs motion: the frame before the newest is centimetres away.
  const auto window = e.WindowKeyframes();
  ASSERT_GE(window.size(), 2u);
  ASSERT_GT((window[window.size() - 2].T_W_B.t() - last_good.T_W_B.t()).norm(), 0.01);
  // Frames and IMU stop for 1.5 s (> max_imu_gap_s 1.0), then both come back.
  const int after_gap = before_gap + 31;
  ASSERT_LT(after_gap + 2, static_cast<int>(s.frames.size()));
  e.ProcessFrame(s.frames[after_gap], ImuBetween(s.imu, s.frames[after_gap - 1].t, s.frames[after_gap].t));
  EXPECT_EQ(e.stats().resets, 1);
  ASSERT_EQ(e.stats().reset_reasons.size(), 1u);
  EXPECT_NE(e.stats().reset_reasons[0].find("no IMU samples"), std::string::npos) << e.stats().reset_reasons[0];
  EXPECT_FALSE(e.initialized());
  Feed(e, s, after_gap + 1, after_gap + 2, after_gap);
  ASSERT_TRUE(e.initialized());
  EXPECT_EQ(e.stats().init_method, "restart from the last good state");
  // The restart pose is the newest good frame's (the frame before it is 3.5 cm further back).
  const StampedPose restart = *e.LatestPose();
  EXPECT_LT((restart.T_W_B.t() - last_good.T_W_B.t()).norm(), 0.005);
}

TEST(EstimatorOptions, NewThresholdsLoadSaveAndCheck) {
  EstimatorOptions o = test::IterationBoundedOptions();
  EXPECT_EQ(o.Check(), "");
  YAML::Node n;
  o.Save(n);
  EXPECT_DOUBLE_EQ(n["init_imu_window_s"].as<double>(), 2.0);
  EXPECT_DOUBLE_EQ(n["rest_max_gyro"].as<double>(), 0.15);
  EXPECT_DOUBLE_EQ(n["pnp_max_translation_m"].as<double>(), 0.3);
  EstimatorOptions bad = o;
  bad.init_imu_window_s = 0.0;
  EXPECT_NE(bad.Check().find("init_imu_window_s"), std::string::npos);
  bad = o;
  bad.pnp_min_inliers = 2;
  EXPECT_NE(bad.Check().find("pnp_min_inliers"), std::string::npos);
  bad = o;
  bad.rest_gravity_tolerance = -1;
  EXPECT_NE(bad.Check().find("rest_gravity_tolerance"), std::string::npos);
}

TEST(EstimatorOptions, TimeOffsetPriorFadeSavesAndMustLieInZeroToOne) {
  EstimatorOptions o = test::IterationBoundedOptions();
  YAML::Node n;
  o.Save(n);
  EXPECT_DOUBLE_EQ(n["td_prior_fade"].as<double>(), 0.97);
  for (double bad : {0.0, -0.5, 1.01, std::nan("")}) {
    EstimatorOptions b = o;
    b.td_prior_fade = bad;
    EXPECT_NE(b.Check().find("td_prior_fade"), std::string::npos) << bad;
  }
  o.td_prior_fade = 1.0;  // no fade: the prior's full memory
  EXPECT_EQ(o.Check(), "");
}

}  // namespace
}  // namespace dkvins::backend
