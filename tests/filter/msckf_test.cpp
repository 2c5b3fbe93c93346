// The MSCKF filter on the feature-level simulation (known ground truth): initialization through
// the sliding window's initializers, accuracy in stereo_imu and mono_imu, the zero-velocity
// update at rest, a Monte-Carlo consistency (NEES) test, and bad options.
#include "filter/msckf.h"

#include <algorithm>
#include <cstdio>

#include <gtest/gtest.h>

#include "core/error.h"
#include "filter/ekf_update.h"
#include "filter/make_estimator.h"
#include "sim/feature_sim.h"

namespace dkvins::filter {
namespace {

sim::FeatureSequence Simulate(sim::TrajectoryKind kind, double duration_s, double static_s, std::uint32_t seed,
                              double pixel_noise = 0.5) {
  sim::SimOptions o;
  o.trajectory = kind;
  o.duration_s = duration_s;
  o.static_s = static_s;
  o.num_landmarks = 800;
  o.pixel_noise_sigma = pixel_noise;
  o.seed = seed;
  o.progress = false;
  return sim::SimulateFeatures(o);
}

// IMU samples in (t0, t1].
ImuSamples ImuBetween(const ImuSamples& imu, Timestamp t0, Timestamp t1) {
  ImuSamples out;
  for (const auto& m : imu)
    if (m.t > t0 && m.t <= t1) out.push_back(m);
  return out;
}

// Feeds frames [first, end) (end -1: all) with the IMU since the previous frame.
void Feed(backend::VioEstimator& e, const sim::FeatureSequence& s, int first, int end, Trajectory* out = nullptr) {
  if (end < 0) end = static_cast<int>(s.frames.size());
  Timestamp prev = first == 0 ? s.imu.front().t - 1 : s.frames[first - 1].t;
  for (int i = first; i < end; ++i) {
    e.ProcessFrame(s.frames[i], ImuBetween(s.imu, prev, s.frames[i].t));
    prev = s.frames[i].t;
    if (out)
      if (auto p = e.LatestPose()) out->push_back(*p);
  }
}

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

backend::EstimatorOptions MsckfType(backend::SensorMode mode) {
  backend::EstimatorOptions o;
  o.type = backend::kMsckfType;
  o.mode = mode;
  return o;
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

// Pose NEES of the IMU at the end of a short run started from the true state.
double FinalPoseNees(std::uint32_t seed, bool fej) {
  const auto s = Simulate(sim::TrajectoryKind::kEasy, 6.0, 0.0, seed);
  MsckfOptions mo;
  mo.first_estimate_jacobians = fej;
  mo.pixel_sigma = 0.5;  // the simulation's
  mo.init_velocity_sigma = 1e-3;
  mo.init_gyro_bias_sigma = 0.003;  // the simulation draws the biases with these
  mo.init_accel_bias_sigma = 0.03;
  mo.init_roll_pitch_sigma_rad = 1e-3;
  Msckf f(MsckfType(backend::SensorMode::kStereoImu), mo, s.cameras, s.noise);
  const int first = 20;  // 1 s in
  const GroundTruthState* g = s.StateAt(s.frames[first].t);
  imu::NavState x;
  x.T_W_B = g->T_W_B;
  x.v_W = g->v_W;
  f.ProcessFrame(s.frames[first - 1], ImuBetween(s.imu, s.imu.front().t - 1, s.frames[first].t));
  f.StartFromState(x, s.frames[first].t);
  Feed(f, s, first + 1, -1);
  if (!f.tracking()) return 1e9;
  const ImuState& est = f.state().imu;
  const GroundTruthState* gt = s.StateAt(est.t);
  Eigen::Matrix<double, 6, 1> err;
  err << so3::Log(Mat3(est.R_W_B.transpose() * gt->T_W_B.R())), gt->T_W_B.t() - est.p_W;
  const Mat6 P = f.state().P.topLeftCorner<6, 6>();
  return err.dot(P.ldlt().solve(err));
}

TEST(Msckf, MonteCarloPoseNeesIsWithinTheChiSquareBounds) {
  const int runs = 20;
  double sum = 0;
  for (int k = 0; k < runs; ++k) sum += FinalPoseNees(100 + k, true);
  const double nees = sum / runs;
  // 95 % two-sided bounds of the mean of `runs` chi-square(6) variables.
  const double lo = ChiSquareQuantile(6 * runs, 0.025) / runs;
  const double hi = ChiSquareQuantile(6 * runs, 0.975) / runs;
  EXPECT_GT(nees, lo);
  EXPECT_LT(nees, hi);
  std::printf("average pose NEES over %d runs: %.2f (bounds %.2f .. %.2f)\n", runs, nees, lo, hi);
  RecordProperty("average_pose_nees", std::to_string(nees));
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
  backend::EstimatorOptions t;
  t.type = "kalman";
  EXPECT_NE(t.Check().find("sliding_window or msckf"), std::string::npos);
}

TEST(Msckf, OptionsRoundTripThroughYaml) {
  MsckfOptions a;
  a.max_clones = 7;
  a.first_estimate_jacobians = false;
  a.pixel_sigma = 1.7;
  YAML::Node n;
  a.Save(n);
  MsckfOptions b;
  b.Load(ConfigNode::LoadString(ToYamlString(n), "test"));
  EXPECT_TRUE(a == b);
  EXPECT_THROW(MsckfOptions().Load(ConfigNode::LoadString("max_clone: 3\n", "cfg.yaml")), ConfigError);
}

}  // namespace
}  // namespace dkvins::filter
