#include "backend/visual_sfm.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/error.h"
#include "sim/feature_sim.h"

namespace dkvins::backend {
namespace {

double AngleDeg(const Mat3& R) { return so3::Log(R).norm() * 180.0 / M_PI; }

// Simulated easy trajectory (1 s static start), 0.5 px noise; a window of 10 frames from
// t = 3 s, every 3rd camera frame (0.15 s apart).
struct SimWindow {
  sim::FeatureSequence seq;
  std::vector<int> idx;  // indices into seq.frames
  std::vector<FrameObservations> obs;
};

const SimWindow& EasyWindow() {
  static const SimWindow w = [] {
    SimWindow s;
    sim::SimOptions o;
    o.trajectory = sim::TrajectoryKind::kEasy;
    o.duration_s = 5.0;
    o.num_landmarks = 1500;
    o.pixel_noise_sigma = 0.5;
    o.progress = false;
    s.seq = sim::SimulateFeatures(o);
    for (int k = 0; k < 10; ++k) {
      s.idx.push_back(60 + 3 * k);
      s.obs.push_back(ObservationsOf(s.seq.frames.at(s.idx.back())));
    }
    return s;
  }();
  return w;
}

SE3 GtCamera(const SimWindow& w, int k) {
  const GroundTruthState* g = w.seq.StateAt(w.seq.frames.at(w.idx[k]).t);
  EXPECT_NE(g, nullptr);
  return g ? g->T_W_B * w.seq.cameras[0].T_B_C : SE3();
}

TEST(VisualSfm, ReproducesGroundTruthPosesUpToScale) {
  const SimWindow& w = EasyWindow();
  const SfmResult r = SolveVisualSfm(w.obs);
  ASSERT_TRUE(r.ok) << r.reason;
  const int n = static_cast<int>(w.obs.size()), l = r.reference_frame;
  ASSERT_GE(l, 0);
  ASSERT_LT(l, n - 1);
  ASSERT_EQ(r.T_c0_C.size(), w.obs.size());
  EXPECT_LT(r.rms_px, 1.0);  // 0.5 px noise -> ~0.5 px RMS
  EXPECT_GT(r.points_c0.size(), 100u);
  // The reference frame is the identity.
  EXPECT_LT(AngleDeg(r.T_c0_C[l].R()), 1e-9);
  EXPECT_LT(r.T_c0_C[l].t().norm(), 1e-9);

  const SE3 T_L_W = GtCamera(w, l).Inverse();
  const double gt_scale = (T_L_W * GtCamera(w, n - 1)).t().norm();
  const double est_scale = r.T_c0_C[n - 1].t().norm();
  ASSERT_GT(gt_scale, 0.3);  // enough baseline in the window
  double max_rot = 0.0, max_pos = 0.0;
  for (int i = 0; i < n; ++i) {
    const SE3 gt = T_L_W * GtCamera(w, i);
    max_rot = std::max(max_rot, AngleDeg(gt.R().transpose() * r.T_c0_C[i].R()));
    max_pos = std::max(max_pos, (gt.t() / gt_scale - r.T_c0_C[i].t() / est_scale).norm());
    for (int j = 0; j < n; ++j) {  // all relative rotations
      const SE3 gtj = T_L_W * GtCamera(w, j);
      const Mat3 rel_gt = gt.R().transpose() * gtj.R();
      const Mat3 rel = r.T_c0_C[i].R().transpose() * r.T_c0_C[j].R();
      EXPECT_LT(AngleDeg(rel_gt.transpose() * rel), 0.5) << i << " " << j;
    }
  }
  EXPECT_LT(max_rot, 0.5);
  EXPECT_LT(max_pos, 0.02);  // of the l -> newest baseline
  // Points up to the same scale.
  double sum = 0.0;
  int m = 0;
  for (const auto& [id, p] : r.points_c0) {
    const Vec3 gt = T_L_W * w.seq.landmarks.at(id - 1).p_W;
    sum += (gt / gt_scale - p / est_scale).norm() / (gt.norm() / gt_scale);
    ++m;
  }
  ASSERT_GT(m, 0);
  EXPECT_LT(sum / m, 0.03);  // mean relative point error
}

// Landmarks in front of a camera that only rotates about its centre.
std::vector<FrameObservations> PureRotation(double noise_px) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> noise(0.0, noise_px / 460.0);
  std::vector<Vec3> pts;
  for (int i = 0; i < 400; ++i) {
    const double z = 3.0 + 3.0 * (u(rng) + 1.0);
    pts.emplace_back(u(rng) * z, u(rng) * z * 0.7, z);
  }
  std::vector<FrameObservations> frames;
  for (int k = 0; k < 10; ++k) {
    const Mat3 R_W_C = so3::Exp(Vec3(0.01, 0.04, 0.005) * k);
    FrameObservations o;
    for (size_t i = 0; i < pts.size(); ++i) {
      const Vec3 p = R_W_C.transpose() * pts[i];
      if (p.z() < 0.5) continue;
      const Vec2 xy = p.head<2>() / p.z() + Vec2(noise(rng), noise(rng));
      if (std::abs(xy.x()) > 0.8 || std::abs(xy.y()) > 0.5) continue;
      o.emplace(i + 1, xy);
    }
    frames.push_back(o);
  }
  return frames;
}

TEST(VisualSfm, PureRotationFailsWithReason) {
  const auto frames = PureRotation(0.5);
  int count = 0;
  ASSERT_GT(MeanParallax(frames.front(), frames.back(), &count) * 460.0, 30.0);  // raw parallax is large
  ASSERT_GT(count, 50);
  const SfmResult r = SolveVisualSfm(frames);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("rotation-compensated parallax"), std::string::npos) << r.reason;
}

TEST(VisualSfm, StaticWindowFailsWithReason) {
  const SimWindow& w = EasyWindow();
  std::vector<FrameObservations> frames(10, w.obs.front());
  const SfmResult r = SolveVisualSfm(frames);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("parallax"), std::string::npos) << r.reason;
}

TEST(VisualSfm, BadInputFailsCleanly) {
  EXPECT_FALSE(SolveVisualSfm({}).ok);
  const SimWindow& w = EasyWindow();
  const SfmResult two = SolveVisualSfm({w.obs[0], w.obs[9]});
  EXPECT_FALSE(two.ok);
  EXPECT_NE(two.reason.find("at least 3 frames"), std::string::npos) << two.reason;
  // No common features at all.
  std::vector<FrameObservations> disjoint(5);
  for (int k = 0; k < 5; ++k)
    for (int i = 0; i < 50; ++i) disjoint[k][FeatureId(1000 * k + i)] = Vec2(0.01 * i, -0.01 * i);
  const SfmResult d = SolveVisualSfm(disjoint);
  EXPECT_FALSE(d.ok);
  EXPECT_FALSE(d.reason.empty());
  SfmOptions bad;
  bad.focal_px = -1;
  EXPECT_THROW(SolveVisualSfm(w.obs, bad), ConfigError);
}

TEST(VisualSfm, ObservationsFromTracksMatchFrames) {
  const SimWindow& w = EasyWindow();
  FeatureManager fm;
  const std::vector<FrameKey> window = {4, 5, 9};  // keys of a window that has slid and dropped frames
  for (int k = 0; k < 3; ++k) fm.AddFrame(window[k], w.seq.frames.at(w.idx[k]));
  const auto obs = ObservationsFromTracks(fm, window);
  ASSERT_EQ(obs.size(), 3u);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(obs[k], w.obs[k]) << k;
}

}  // namespace
}  // namespace dkvins::backend
