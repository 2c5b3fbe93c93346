// FeatureManager on its own: tracks, parallax (plain and rotation-compensated), triangulation
// against the simulation's landmarks, and a frame leaving the window (the others keep their keys).
#include "backend/feature_manager.h"

#include <gtest/gtest.h>

#include <map>
#include <vector>

#include "core/error.h"
#include "sim/feature_sim.h"

namespace dkvins::backend {
namespace {

const sim::FeatureSequence& Sequence() {
  static const sim::FeatureSequence s = [] {
    sim::SimOptions o;
    o.trajectory = sim::TrajectoryKind::kEasy;
    o.duration_s = 4.0;
    o.num_landmarks = 2000;
    o.pixel_noise_sigma = 0.0;
    o.seed = 4;
    o.progress = false;
    return sim::SimulateFeatures(o);
  }();
  return s;
}

// Ground-truth camera poses of the given sequence frames under the keys `keys` (same length).
CameraPoses TruePoses(const sim::FeatureSequence& s, const std::vector<int>& frames, const std::vector<FrameKey>& keys) {
  CameraPoses c;
  for (size_t k = 0; k < frames.size(); ++k) {
    const SE3 T = s.StateAt(s.frames[frames[k]].t)->T_W_B;
    c.Add(keys[k], T * s.cameras[0].T_B_C, T * s.cameras[1].T_B_C);
  }
  return c;
}

TEST(FeatureManager, AddFrameCountsTrackedFeaturesAndParallaxIsZeroAtRest) {
  const auto& s = Sequence();
  FeatureManager fm;
  EXPECT_EQ(fm.AddFrame(0, s.frames[0]), 0);  // nothing tracked yet
  const int tracked = fm.AddFrame(1, s.frames[1]);
  EXPECT_GT(tracked, 20);
  int common = 0;
  for (const auto& f1 : s.frames[1].features)
    for (const auto& f0 : s.frames[0].features) common += f0.id == f1.id;
  EXPECT_EQ(tracked, common);
  int n = 0;
  // The sequence starts with 1 s at rest and no pixel noise: the images do not move.
  EXPECT_LT(fm.MeanParallax(0, 1, &n), 1e-9);
  EXPECT_EQ(n, tracked);
  EXPECT_LT(fm.MedianParallax(0, 1, &n), 1e-9);
}

TEST(FeatureManager, RotationCompensatedParallaxRemovesTheRotation) {
  const auto& s = Sequence();
  const int a = 40, b = 41;  // moving
  FeatureManager fm;
  fm.AddFrame(0, s.frames[a]);
  fm.AddFrame(1, s.frames[b]);
  const CameraPoses c = TruePoses(s, {a, b}, {0, 1});
  const Mat3 R_Cb_Ca = c.T_W_C0[1].R().transpose() * c.T_W_C0[0].R();
  int n = 0, m = 0;
  const double plain = fm.MeanParallax(0, 1, &n);
  const double compensated = fm.MeanParallax(0, 1, R_Cb_Ca, &m);
  EXPECT_EQ(n, m);
  EXPECT_GT(n, 15);
  // Independent computation from the landmarks: a's ray rotated into b against b's observation
  // (no pixel noise, so the observations are the exact projections).
  double sum = 0;
  int k = 0;
  const SE3 T_Cb_Ca = c.T_W_C0[1].Inverse() * c.T_W_C0[0];
  for (const auto& [id, t] : fm.tracks()) {
    if (t.obs.size() != 2) continue;
    const Vec3 p_W = s.landmarks[id - 1].p_W;
    const Vec3 pa = c.T_W_C0[0].Inverse() * p_W;
    const Vec3 rot = T_Cb_Ca.R() * pa;                // a's ray rotated into b
    const Vec3 pb = T_Cb_Ca * pa;                     // the point seen from b
    sum += (rot.head<2>() / rot.z() - pb.head<2>() / pb.z()).norm();
    ++k;
  }
  ASSERT_EQ(k, n);
  EXPECT_NEAR(compensated, sum / k, 1e-6);
  EXPECT_NE(plain, compensated);
  // Identity rotation: the same as the plain parallax.
  EXPECT_DOUBLE_EQ(fm.MeanParallax(0, 1, Mat3::Identity(), &m), plain);
}

TEST(FeatureManager, TriangulatesLandmarksFromTruePosesAndKeepsThemWhenTheAnchorLeaves) {
  const auto& s = Sequence();
  const std::vector<int> frames = {30, 34, 38, 42};
  const std::vector<FrameKey> keys = {10, 11, 13, 17};  // a window that has slid and dropped frames
  FeatureManager fm;
  for (size_t w = 0; w < frames.size(); ++w) fm.AddFrame(keys[w], s.frames[frames[w]]);
  const CameraPoses c = TruePoses(s, frames, keys);
  const int n = fm.Triangulate(c, 0.3 * M_PI / 180.0, 0.1, 50.0);
  EXPECT_GT(n, 15);
  int checked = 0;
  for (const auto& [id, t] : fm.tracks()) {
    if (!t.HasDepth()) continue;
    EXPECT_LT((FeatureManager::PointInWorld(t, c) - s.landmarks[id - 1].p_W).norm(), 1e-3) << id;
    ++checked;
  }
  EXPECT_EQ(checked, n);
  std::map<FeatureId, std::vector<FrameKey>> keys_before;
  for (const auto& [id, t] : fm.tracks())
    for (const auto& o : t.obs) keys_before[id].push_back(o.key);
  // The oldest frame leaves: depths anchored there move to the next observing frame, and every
  // other observation keeps its key.
  fm.RemoveFrame(10, c);
  const CameraPoses after = TruePoses(s, {34, 38, 42}, {11, 13, 17});
  int moved = 0;
  for (const auto& [id, t] : fm.tracks()) {
    std::vector<FrameKey> expected;
    for (FrameKey k : keys_before.at(id))
      if (k != 10) expected.push_back(k);
    std::vector<FrameKey> now;
    for (const auto& o : t.obs) now.push_back(o.key);
    EXPECT_EQ(now, expected) << id;
    if (t.HasDepth()) {
      EXPECT_LT((FeatureManager::PointInWorld(t, after) - s.landmarks[id - 1].p_W).norm(), 1e-3) << id;
      moved += keys_before.at(id).front() == 10;
    }
  }
  EXPECT_GT(moved, 5);  // depths did move to a new anchor
  for (const auto& [id, before] : keys_before) {
    if (before != std::vector<FrameKey>{10}) continue;
    EXPECT_EQ(fm.tracks().count(id), 0u) << id;  // seen only in the frame that left
  }
}

TEST(FeatureManager, CameraPosesRejectKeysOutOfOrderAndKeysNotInTheWindow) {
  CameraPoses c;
  c.Add(3, SE3(), SE3());
  c.Add(8, SE3(), SE3());
  EXPECT_EQ(c.Index(8), 1u);
  EXPECT_THROW(c.Index(5), Error);
  EXPECT_THROW(c.Add(8, SE3(), SE3()), Error);
}

}  // namespace
}  // namespace dkvins::backend
