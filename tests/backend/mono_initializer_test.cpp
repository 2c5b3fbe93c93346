#include "backend/mono_initializer.h"

#include <cmath>
#include <iostream>
#include <random>

#include <gtest/gtest.h>

#include "core/error.h"
#include "imu/imu_interval.h"
#include "sim/feature_sim.h"

namespace dkvins::backend {
namespace {

double AngleDeg(const Mat3& R) { return so3::Log(R).norm() * 180.0 / M_PI; }
double Yaw(const Mat3& R) { return std::atan2(R(1, 0), R(0, 0)); }

// Easy trajectory (1 s static start), 0.5 px pixel noise, IMU noise and biases on (gyro bias
// 0.01 rad/s per axis so that ignoring it would fail the checks).
const sim::FeatureSequence& Sequence() {
  static const sim::FeatureSequence s = [] {
    sim::SimOptions o;
    o.trajectory = sim::TrajectoryKind::kEasy;
    o.duration_s = 6.0;
    o.num_landmarks = 1500;
    o.pixel_noise_sigma = 0.5;
    o.initial_gyro_bias_sigma = 0.01;
    o.seed = 5;
    o.progress = false;
    return sim::SimulateFeatures(o);
  }();
  return s;
}

struct Window {
  std::vector<int> idx;
  std::vector<FrameObservations> obs;
  std::vector<std::shared_ptr<imu::Preintegration>> pre;
};

// `count` frames from camera frame `first`, every `step`-th; preintegrations with zero biases.
Window MakeWindow(const sim::FeatureSequence& s, int first, int count, int step) {
  Window w;
  for (int k = 0; k < count; ++k) {
    const int i = first + step * k;
    w.idx.push_back(i);
    w.obs.push_back(ObservationsOf(s.frames.at(i)));
    if (k == 0) {
      w.pre.push_back(nullptr);
      continue;
    }
    auto p = std::make_shared<imu::Preintegration>(Vec3::Zero(), Vec3::Zero(), s.noise);
    p->Add(imu::SamplesInInterval(s.imu, s.frames.at(w.idx[k - 1]).t, s.frames.at(i).t));
    w.pre.push_back(p);
  }
  return w;
}

struct Errors {
  double scale = 0, gravity_deg = 0, rot_deg = 0, pos_m = 0, vel_mps = 0, bg = 0, bg_true = 0, ba = 0, points_m = 0;
};

// Compares the initializer's states with the ground truth brought into its convention (first
// body at the origin, yaw removed). The yaw offset is taken from the first rotations (a plain
// ZYX yaw is ill-conditioned with the EuRoC IMU's x axis pointing up).
Errors Compare(const sim::FeatureSequence& s, const Window& w, const MonoInitResult& r) {
  Errors e;
  std::vector<GroundTruthState> gt;
  for (int i : w.idx) gt.push_back(*s.StateAt(s.frames.at(i).t));
  const Mat3 D = r.states[0].T_W_B.R() * gt[0].T_W_B.R().transpose();  // ~ a rotation about z
  const Mat3 R_yaw = Eigen::AngleAxisd(std::atan2(D(1, 0) - D(0, 1), D(0, 0) + D(1, 1)), Vec3::UnitZ()).toRotationMatrix();
  const int n = static_cast<int>(gt.size());
  for (int k = 0; k < n; ++k) {
    const Mat3 R_gt = R_yaw * gt[k].T_W_B.R();
    const Vec3 p_gt = R_yaw * (gt[k].T_W_B.t() - gt[0].T_W_B.t());
    const imu::NavState& x = r.states[k];
    e.rot_deg = std::max(e.rot_deg, AngleDeg(R_gt.transpose() * x.T_W_B.R()));
    e.pos_m = std::max(e.pos_m, (p_gt - x.T_W_B.t()).norm());
    e.vel_mps = std::max(e.vel_mps, (R_yaw * gt[k].v_W - x.v_W).norm());
    const Vec3 up_gt = gt[k].T_W_B.R().transpose() * Vec3::UnitZ(), up = x.T_W_B.R().transpose() * Vec3::UnitZ();
    e.gravity_deg = std::max(e.gravity_deg, std::acos(std::min(1.0, up_gt.dot(up))) * 180.0 / M_PI);
  }
  const double gt_len = (gt[n - 1].T_W_B.t() - gt[0].T_W_B.t()).norm();
  const double len = (r.states[n - 1].T_W_B.t() - r.states[0].T_W_B.t()).norm();
  e.scale = std::abs(len / gt_len - 1.0);
  e.bg = (r.gyro_bias - gt[0].gyro_bias).norm();
  e.bg_true = gt[0].gyro_bias.norm();
  e.ba = (r.accel_bias - gt[0].accel_bias).norm();
  for (const auto& [id, p] : r.points_W) e.points_m += (R_yaw * (s.landmarks.at(id - 1).p_W - gt[0].T_W_B.t()) - p).norm();
  if (!r.points_W.empty()) e.points_m /= r.points_W.size();
  std::cout << "mono init: scale err " << 100 * e.scale << " %, gravity " << e.gravity_deg << " deg, rot " << e.rot_deg
            << " deg, pos " << e.pos_m << " m, vel " << e.vel_mps << " m/s, bg err " << e.bg << " rad/s (|bg| " << e.bg_true
            << "), ba err " << e.ba << ", |g| linear " << r.gravity_norm_linear << ", rms " << r.alignment_rms
            << ", path " << gt_len << " m\n";
  return e;
}

// Window: 10 frames from t = 3 s, every 5th camera frame (0.25 s apart, 2.25 s in all).
TEST(MonoInitializer, RecoversScaleGravityVelocityAndGyroBias) {
  const sim::FeatureSequence& s = Sequence();
  const Window w = MakeWindow(s, 60, 10, 5);
  const MonoInitResult r = InitializeMonoInertial(w.obs, w.pre, s.cameras[0].T_B_C);
  ASSERT_TRUE(r.ok) << r.reason;
  ASSERT_EQ(r.states.size(), w.idx.size());
  ASSERT_EQ(r.preintegrations.size(), w.idx.size());
  const Errors e = Compare(s, w, r);
  EXPECT_LT(e.scale, 0.05);
  EXPECT_LT(e.gravity_deg, 1.0);
  EXPECT_LT(e.rot_deg, 1.0);
  EXPECT_LT(e.pos_m, 0.05);
  EXPECT_LT(e.vel_mps, 0.05);
  EXPECT_GT(e.bg_true, 0.006);  // the bias check below is meaningful
  EXPECT_LT(e.bg, 0.003);
  EXPECT_LT(e.points_m, 0.1);
  EXPECT_LT(std::abs(r.gravity_norm_linear - 9.81), 1.0);
  EXPECT_NEAR(r.gravity_c0.norm(), 9.81, 1e-9);
  EXPECT_EQ(r.states[0].T_W_B.t().norm(), 0.0);
  EXPECT_NEAR(Yaw(r.states[0].T_W_B.R()), 0.0, 1e-9);
  ASSERT_GT(r.points_W.size(), 100u);

  // The states agree with the re-integrated IMU terms (small position/velocity residuals).
  const int n = static_cast<int>(r.states.size());
  for (int k = 0; k < n; ++k) EXPECT_EQ(r.states[k].ba, r.accel_bias);
  for (int k = 1; k < n; ++k) {
    ASSERT_TRUE(r.preintegrations[k]);
    EXPECT_LT((r.preintegrations[k]->bg_lin() - r.gyro_bias).norm(), 1e-12);
    EXPECT_LT((r.preintegrations[k]->ba_lin() - r.accel_bias).norm(), 1e-12);
    const imu::Vec15 res = r.preintegrations[k]->Evaluate(r.states[k - 1], r.states[k]);
    EXPECT_LT(res.segment<3>(imu::kIdxP).norm(), 0.02) << k;
    EXPECT_LT(res.segment<3>(imu::kIdxV).norm(), 0.05) << k;
    EXPECT_LT(res.segment<3>(imu::kIdxR).norm(), 0.005) << k;
  }
  // Inputs are not modified.
  for (int k = 1; k < n; ++k) EXPECT_TRUE(w.pre[k]->bg_lin().isZero());
}

// Other simulated trajectories (the seed changes motion, landmarks, noise and biases).
TEST(MonoInitializer, AccurateAcrossSeeds) {
  int ok = 0;
  for (std::uint32_t seed : {1u, 3u, 4u, 6u, 7u, 8u}) {
    sim::SimOptions o;
    o.duration_s = 6.0;
    o.num_landmarks = 1500;
    o.pixel_noise_sigma = 0.5;
    o.seed = seed;
    o.progress = false;
    const sim::FeatureSequence s = sim::SimulateFeatures(o);
    const Window w = MakeWindow(s, 60, 10, 5);
    const MonoInitResult r = InitializeMonoInertial(w.obs, w.pre, s.cameras[0].T_B_C);
    if (!r.ok) {
      ADD_FAILURE() << "seed " << seed << ": " << r.reason;
      continue;
    }
    ++ok;
    const Errors e = Compare(s, w, r);
    EXPECT_LT(e.scale, 0.05) << seed;
    EXPECT_LT(e.gravity_deg, 1.0) << seed;
    EXPECT_LT(e.vel_mps, 0.1) << seed;
    EXPECT_LT(e.bg, 0.003) << seed;
  }
  EXPECT_EQ(ok, 6);
}

// Without estimating the accelerometer bias (VINS-Mono's choice) the same window still aligns.
TEST(MonoInitializer, WorksWithoutAccelBiasEstimation) {
  const sim::FeatureSequence& s = Sequence();
  const Window w = MakeWindow(s, 60, 10, 5);
  MonoInitOptions o;
  o.estimate_accel_bias = false;
  const MonoInitResult r = InitializeMonoInertial(w.obs, w.pre, s.cameras[0].T_B_C, o);
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_TRUE(r.accel_bias.isZero());
  const Errors e = Compare(s, w, r);
  EXPECT_LT(e.scale, 0.08);
  EXPECT_LT(e.gravity_deg, 1.0);
}

TEST(MonoInitializer, ApplyInitialDepthsSetsMetricDepths) {
  const sim::FeatureSequence& s = Sequence();
  const Window w = MakeWindow(s, 60, 10, 5);
  FeatureManager fm;
  // Keys as a window that has slid: they start at 7 (state k is the frame with key 7 + k).
  std::vector<FrameKey> window;
  for (size_t k = 0; k < w.idx.size(); ++k) {
    window.push_back(static_cast<FrameKey>(7 + k));
    fm.AddFrame(window.back(), s.frames.at(w.idx[k]));
  }
  const auto obs = ObservationsFromTracks(fm, window);
  const SE3& T_B_C = s.cameras[0].T_B_C;
  const MonoInitResult r = InitializeMonoInertial(obs, w.pre, T_B_C);
  ASSERT_TRUE(r.ok) << r.reason;
  const int set = ApplyInitialDepths(r, T_B_C, window, &fm);
  EXPECT_GT(set, 100);
  int checked = 0;
  double rel = 0.0;
  for (const auto& [id, t] : fm.tracks()) {
    if (!t.HasDepth()) continue;
    const GroundTruthState* g = s.StateAt(s.frames.at(w.idx[static_cast<size_t>(t.anchor_key() - 7)]).t);
    const double z_gt = ((g->T_W_B * T_B_C).Inverse() * s.landmarks.at(id - 1).p_W).z();
    rel += std::abs(1.0 / t.inv_depth / z_gt - 1.0);
    ++checked;
  }
  ASSERT_EQ(checked, set);
  EXPECT_LT(rel / checked, 0.05);
  MonoInitResult failed;
  EXPECT_EQ(ApplyInitialDepths(failed, T_B_C, window, &fm), 0);
}

TEST(MonoInitializer, StaticStartFailsWithReason) {
  const sim::FeatureSequence& s = Sequence();
  const Window w = MakeWindow(s, 1, 10, 2);  // inside the 1 s static start
  const MonoInitResult r = InitializeMonoInertial(w.obs, w.pre, s.cameras[0].T_B_C);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("parallax"), std::string::npos) << r.reason;
}

// The body spins about world z at a fixed point (no translation): the camera only rotates.
TEST(MonoInitializer, PureRotationFailsWithReason) {
  const SE3 T_B_C(Mat3(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitX())), Vec3::Zero());  // camera looks along -y_B (horizontal)
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> px(0.0, 0.5 / 460.0);
  std::vector<Vec3> pts;
  for (int i = 0; i < 3000; ++i) {  // a ring of landmarks around the body
    const double a = M_PI * u(rng), d = 4.0 + 2.0 * u(rng);
    pts.emplace_back(d * std::cos(a), d * std::sin(a), 1.5 * u(rng));
  }
  const double w_z = 0.5;  // rad/s
  const ImuNoise noise;
  std::vector<FrameObservations> obs;
  std::vector<std::shared_ptr<imu::Preintegration>> pre;
  for (int k = 0; k < 10; ++k) {
    const double t = 0.15 * k;
    const SE3 T_W_C = SE3(Mat3(so3::Exp(Vec3(0, 0, w_z * t))), Vec3::Zero()) * T_B_C;
    FrameObservations o;
    for (size_t i = 0; i < pts.size(); ++i) {
      const Vec3 p = T_W_C.Inverse() * pts[i];
      if (p.z() < 0.5) continue;
      const Vec2 xy = p.head<2>() / p.z() + Vec2(px(rng), px(rng));
      if (std::abs(xy.x()) < 0.7 && std::abs(xy.y()) < 0.5) o.emplace(i + 1, xy);
    }
    obs.push_back(o);
    if (k == 0) {
      pre.push_back(nullptr);
      continue;
    }
    auto p = std::make_shared<imu::Preintegration>(Vec3::Zero(), Vec3::Zero(), noise);
    for (int j = 0; j <= 30; ++j) {
      ImuSample m;
      m.t = static_cast<Timestamp>((0.15 * (k - 1) + 0.005 * j) * 1e9);
      m.gyro = Vec3(0, 0, w_z);
      m.accel = Vec3(0, 0, 9.81);
      p->Add(m);
    }
    pre.push_back(p);
  }
  const MonoInitResult r = InitializeMonoInertial(obs, pre, T_B_C);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("visual SfM"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("pure rotation"), std::string::npos) << r.reason;
}

TEST(MonoInitializer, BadInputFailsCleanly) {
  const sim::FeatureSequence& s = Sequence();
  Window w = MakeWindow(s, 60, 6, 3);
  const SE3& T_B_C = s.cameras[0].T_B_C;
  auto short_pre = w.pre;
  short_pre.pop_back();
  MonoInitResult r = InitializeMonoInertial(w.obs, short_pre, T_B_C);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("preintegrations"), std::string::npos) << r.reason;
  auto null_pre = w.pre;
  null_pre[3] = nullptr;
  r = InitializeMonoInertial(w.obs, null_pre, T_B_C);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("between frames 2 and 3"), std::string::npos) << r.reason;
  r = InitializeMonoInertial({w.obs[0], w.obs[1], w.obs[2]}, {w.pre[0], w.pre[1], w.pre[2]}, T_B_C);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("at least 4 frames"), std::string::npos) << r.reason;
  MonoInitOptions bad;
  bad.gravity_norm = 0;
  EXPECT_THROW(InitializeMonoInertial(w.obs, w.pre, T_B_C, bad), ConfigError);
}

// IMU that disagrees with the images (accelerometer scaled by 3) must be refused, not aligned.
TEST(MonoInitializer, InconsistentImuFailsWithReason) {
  const sim::FeatureSequence& s = Sequence();
  Window w = MakeWindow(s, 60, 10, 5);
  for (size_t k = 1; k < w.pre.size(); ++k) {
    ImuSamples m = imu::SamplesInInterval(s.imu, s.frames.at(w.idx[k - 1]).t, s.frames.at(w.idx[k]).t);
    for (auto& x : m) x.accel *= 3.0;
    auto p = std::make_shared<imu::Preintegration>(Vec3::Zero(), Vec3::Zero(), s.noise);
    p->Add(m);
    w.pre[k] = p;
  }
  const MonoInitResult r = InitializeMonoInertial(w.obs, w.pre, s.cameras[0].T_B_C);
  EXPECT_FALSE(r.ok);
  EXPECT_FALSE(r.reason.empty());
  std::cout << "inconsistent IMU: " << r.reason << "\n";
}

}  // namespace
}  // namespace dkvins::backend

