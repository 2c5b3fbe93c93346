// The MSCKF filter on the feature-level simulation (known ground truth): initialization through
// the sliding window's initializers, accuracy in stereo_imu and mono_imu, the zero-velocity
// update at rest, IMU gaps, and bad options (the Monte-Carlo consistency run: msckf_consistency_test.cpp).
#include "filter/msckf.h"

#include <algorithm>
#include <cstdio>

#include <gtest/gtest.h>

#include "core/error.h"
#include "filter/ekf_update.h"
#include "filter/make_estimator.h"
#include "msckf_sim_feed.h"
#include "sim/feature_sim.h"

namespace dkvins::filter {
namespace {

using test::Feed;
using test::ImuBetween;
using test::MsckfType;
using test::Simulate;

// Position error after aligning the first estimated pose onto the ground truth (no fitting).
double FinalDriftM(const Trajectory& est, const sim::FeatureSequence& s) {
  const GroundTruthState* g0 = s.StateAt(est.front().t);
  const GroundTruthState* g1 = s.StateAt(est.back().t);
  if (!g0 || !g1) return 1e9;
  const SE3 align = g0->T_W_B * est.front().T_W_B.Inverse();
  return ((align * est.back().T_W_B).t() - g1->T_W_B.t()).norm();
}

double PathLengthM(const sim::FeatureSequence& s, Timestamp t0, Timestamp t1) {
  double len = 0;
  for (size_t i = 1; i < s.gt.size(); ++i)
    if (s.gt[i].t > t0 && s.gt[i].t <= t1) len += (s.gt[i].T_W_B.t() - s.gt[i - 1].T_W_B.t()).norm();
  return len;
}

TEST(Msckf, StereoImuInitializesThroughTheSlidingWindowAndDriftsUnderOnePercent) {
  const auto s = Simulate(sim::TrajectoryKind::kEasy, 12.0, 1.0, 3);
  const auto e = MakeVioEstimator(MsckfType(backend::SensorMode::kStereoImu), MsckfOptions{}, s.cameras, s.noise);
  auto* f = dynamic_cast<Msckf*>(e.get());
  ASSERT_NE(f, nullptr);
  Trajectory est;
  Feed(*e, s, 0, -1, &est);
  ASSERT_TRUE(f->tracking());
  EXPECT_EQ(e->stats().resets, 0) << e->stats().reset_reasons.front();
  EXPECT_NE(e->stats().init_method.find("then msckf"), std::string::npos) << e->stats().init_method;
  const double len = PathLengthM(s, est.front().t, est.back().t);
  EXPECT_GT(len, 5.0);
  EXPECT_LT(FinalDriftM(est, s), 0.01 * len) << "path " << len << " m";
  RecordProperty("drift_m", std::to_string(FinalDriftM(est, s)));
  EXPECT_FALSE(e->TakeFinishedKeyframes().empty());
  EXPECT_EQ(static_cast<int>(e->WindowKeyframes().size()), MsckfOptions{}.max_clones);
}

TEST(Msckf, MonoImuInitializesAndDriftsUnderThreePercent) {
  const auto s = Simulate(sim::TrajectoryKind::kEasy, 14.0, 0.0, 4);
  const auto e = MakeVioEstimator(MsckfType(backend::SensorMode::kMonoImu), MsckfOptions{}, s.cameras, s.noise);
  Trajectory est;
  Feed(*e, s, 0, -1, &est);
  ASSERT_TRUE(dynamic_cast<Msckf*>(e.get())->tracking());
  EXPECT_EQ(e->stats().resets, 0);
  const double len = PathLengthM(s, est.front().t, est.back().t);
  EXPECT_LT(FinalDriftM(est, s), 0.03 * len) << "path " << len << " m, " << e->stats().init_method;
}

// SLAM features on: long tracks join the state, the state holds no more than the limit, and the
// drift bounds of the pure MSCKF still hold (stereo and mono).
void ExpectSlamFeaturesTracked(backend::SensorMode mode, double max_drift_fraction) {
  const auto s = Simulate(sim::TrajectoryKind::kEasy, 12.0, 1.0, 3);
  MsckfOptions mo;
  mo.max_slam_features = 25;
  const auto e = MakeVioEstimator(MsckfType(mode), mo, s.cameras, s.noise);
  auto* f = dynamic_cast<Msckf*>(e.get());
  Trajectory est;
  size_t most = 0;
  Timestamp prev = s.imu.front().t - 1;
  for (const auto& fr : s.frames) {
    e->ProcessFrame(fr, ImuBetween(s.imu, prev, fr.t));
    prev = fr.t;
    if (auto p = e->LatestPose()) est.push_back(*p);
    if (f->tracking()) most = std::max(most, f->state().slam.size());
  }
  ASSERT_TRUE(f->tracking());
  EXPECT_EQ(e->stats().resets, 0);
  EXPECT_GT(f->slam_features_initialized(), 25);
  EXPECT_GT(most, 10u);
  EXPECT_LE(most, 25u);
  for (const SlamFeature& sf : f->state().slam) EXPECT_GT(sf.abr.z(), 0.0);
  const double len = PathLengthM(s, est.front().t, est.back().t);
  EXPECT_LT(FinalDriftM(est, s), max_drift_fraction * len) << "path " << len << " m";
  ::testing::Test::RecordProperty("drift_m", std::to_string(FinalDriftM(est, s)));
  std::printf("drift %.4f m over %.1f m, %d SLAM features initialized, at most %zu in the state\n",
              FinalDriftM(est, s), len, f->slam_features_initialized(), most);
}

TEST(Msckf, StereoImuWithSlamFeaturesKeepsThemInTheStateAndDriftsUnderOnePercent) {
  ExpectSlamFeaturesTracked(backend::SensorMode::kStereoImu, 0.01);
}

TEST(Msckf, MonoImuWithSlamFeaturesKeepsThemInTheStateAndDriftsUnderThreePercent) {
  ExpectSlamFeaturesTracked(backend::SensorMode::kMonoImu, 0.03);
}

TEST(Msckf, AtRestTheZeroVelocityUpdateHoldsThePositionWithinOneCentimetre) {
  const auto s = Simulate(sim::TrajectoryKind::kEasy, 7.0, 5.0, 5, 0.2);  // 5 s at rest
  // 0.2 px: KLT's jitter on a still image; at 0.5 px i.i.d. per frame the median image motion
  // of a still camera is ~0.8 px, above static_parallax_px.
  const auto e = MakeVioEstimator(MsckfType(backend::SensorMode::kStereoImu), MsckfOptions{}, s.cameras, s.noise);
  Trajectory est;
  const int rest_frames = 95;  // 4.75 s
  Feed(*e, s, 0, rest_frames, &est);
  ASSERT_TRUE(dynamic_cast<Msckf*>(e.get())->tracking()) << e->stats().last_init_failure;
  EXPECT_GT(e->stats().static_frames, 50);
  double worst = 0;
  for (const auto& p : est) worst = std::max(worst, (p.T_W_B.t() - est.front().T_W_B.t()).norm());
  EXPECT_LT(worst, 0.01);
}

TEST(Msckf, ImuGapRestartsTheInitializerAndTrackingResumesAsANewSegment) {
  auto s = Simulate(sim::TrajectoryKind::kEasy, 10.0, 1.0, 6);
  const Timestamp gap0 = s.frames[100].t, gap1 = s.frames[130].t;  // 1.5 s without IMU
  s.imu.erase(std::remove_if(s.imu.begin(), s.imu.end(), [&](const ImuSample& m) { return m.t > gap0 && m.t < gap1; }),
              s.imu.end());
  const auto e = MakeVioEstimator(MsckfType(backend::SensorMode::kStereoImu), MsckfOptions{}, s.cameras, s.noise);
  e->EnableKeyframeData(true);
  Trajectory est;
  Feed(*e, s, 0, -1, &est);
  EXPECT_GE(e->stats().resets, 1);
  EXPECT_NE(e->stats().reset_reasons.front().find("IMU"), std::string::npos) << e->stats().reset_reasons.front();
  EXPECT_TRUE(dynamic_cast<Msckf*>(e.get())->tracking());
  EXPECT_EQ(e->stats().initializations, 2);
  const auto data = e->TakeFinishedKeyframeData();
  ASSERT_FALSE(data.empty());
  EXPECT_EQ(data.front().segment, 0);
  EXPECT_EQ(data.back().segment, 1);  // keyframes after the restart belong to a new segment
  for (const auto& p : est) ASSERT_TRUE(p.T_W_B.t().allFinite());
}

TEST(Msckf, ShortImuDropoutIsBridgedWithoutAReset) {
  auto s = Simulate(sim::TrajectoryKind::kEasy, 8.0, 1.0, 7);
  const Timestamp gap0 = s.frames[100].t, gap1 = s.frames[104].t;  // 0.2 s without IMU
  s.imu.erase(std::remove_if(s.imu.begin(), s.imu.end(), [&](const ImuSample& m) { return m.t > gap0 && m.t < gap1; }),
              s.imu.end());
  const auto e = MakeVioEstimator(MsckfType(backend::SensorMode::kStereoImu), MsckfOptions{}, s.cameras, s.noise);
  Trajectory est;
  Feed(*e, s, 0, -1, &est);
  EXPECT_EQ(e->stats().resets, 0);
  const double len = PathLengthM(s, est.front().t, est.back().t);
  EXPECT_LT(FinalDriftM(est, s), 0.02 * len);
}

TEST(Msckf, RefusesVisionOnlyModeAndBadOptions) {
  const auto s = Simulate(sim::TrajectoryKind::kEasy, 3.0, 1.0, 1);
  backend::EstimatorOptions o = MsckfType(backend::SensorMode::kStereo);
  EXPECT_NE(o.Check().find("msckf needs mode"), std::string::npos);
  EXPECT_THROW(Msckf(o, MsckfOptions{}, s.cameras, s.noise), ConfigError);
  MsckfOptions bad;
  bad.max_clones = 1;
  EXPECT_NE(bad.Check().find("max_clones"), std::string::npos);
  EXPECT_THROW(Msckf(MsckfType(backend::SensorMode::kStereoImu), bad, s.cameras, s.noise), ConfigError);
  MsckfOptions negative_slam;
  negative_slam.max_slam_features = -1;
  EXPECT_NE(negative_slam.Check().find("max_slam_features"), std::string::npos);
  backend::EstimatorOptions t;
  t.type = "kalman";
  EXPECT_NE(t.Check().find("sliding_window or msckf"), std::string::npos);
}

TEST(Msckf, OptionsRoundTripThroughYaml) {
  MsckfOptions a;
  a.max_clones = 7;
  a.first_estimate_jacobians = false;
  a.pixel_sigma = 1.7;
  a.max_slam_features = 30;
  YAML::Node n;
  a.Save(n);
  MsckfOptions b;
  b.Load(ConfigNode::LoadString(ToYamlString(n), "test"));
  EXPECT_TRUE(a == b);
  EXPECT_THROW(MsckfOptions().Load(ConfigNode::LoadString("max_clone: 3\n", "cfg.yaml")), ConfigError);
}

}  // namespace
}  // namespace dkvins::filter
