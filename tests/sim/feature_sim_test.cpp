#include "sim/feature_sim.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>

#include <gtest/gtest.h>

#include "support/test_paths.h"

namespace dkvins::sim {
namespace {

SimOptions Opts(TrajectoryKind kind) {
  SimOptions o;
  o.trajectory = kind;
  o.duration_s = 10.0;
  o.DisableNoise();
  o.progress = false;
  return o;
}

TEST(FeatureSim, NoiseFreeObservationsReprojectExactly) {
  for (TrajectoryKind kind : {TrajectoryKind::kEasy, TrajectoryKind::kAggressive}) {
    const FeatureSequence s = SimulateFeatures(Opts(kind));
    ASSERT_EQ(s.frames.size(), 201u);
    ASSERT_EQ(s.cameras.size(), 2u);
    size_t total = 0, right = 0;
    double max_px = 0.0, max_xy = 0.0;
    for (const FeatureFrame& f : s.frames) {
      const GroundTruthState* g = s.StateAt(f.t);
      ASSERT_NE(g, nullptr);
      EXPECT_GT(f.features.size(), 60u) << ToString(kind) << " t=" << f.t;
      for (const TrackedFeature& tf : f.features) {
        const Vec3& p_W = s.landmarks.at(tf.id - 1).p_W;
        for (int c = 0; c < (tf.has_right ? 2 : 1); ++c) {
          const Vec3 p_C = (g->T_W_B * s.cameras[c].T_B_C).Inverse() * p_W;
          Vec2 uv;
          ASSERT_TRUE(s.cameras[c].camera.Project(p_C, &uv));
          max_px = std::max(max_px, (uv - (c ? tf.uv1 : tf.uv0)).norm());
          max_xy = std::max(max_xy, (p_C.head<2>() / p_C.z() - (c ? tf.xy1 : tf.xy0)).norm());
        }
        ++total;
        right += tf.has_right;
      }
    }
    EXPECT_LT(max_px, 1e-6) << ToString(kind);
    EXPECT_LT(max_xy, 1e-8) << ToString(kind);
    EXPECT_GT(right, total / 2) << ToString(kind);  // most features seen by both cameras
  }
}

TEST(FeatureSim, IdsAreStableAndTrackLengthsCount) {
  const FeatureSequence s = SimulateFeatures(Opts(TrajectoryKind::kLoop));
  std::map<FeatureId, int> prev;
  int long_tracks = 0;
  for (const FeatureFrame& f : s.frames) {
    std::map<FeatureId, int> cur;
    for (const TrackedFeature& tf : f.features) {
      ASSERT_EQ(cur.count(tf.id), 0u) << "duplicate id";
      const auto it = prev.find(tf.id);
      EXPECT_EQ(tf.track_length, it == prev.end() ? 1 : it->second + 1);
      cur[tf.id] = tf.track_length;
      long_tracks += tf.track_length >= 20;
    }
    prev = std::move(cur);
  }
  EXPECT_GT(long_tracks, 1000);
}

TEST(FeatureSim, PixelNoiseAndOutliersAsConfigured) {
  SimOptions o = Opts(TrajectoryKind::kEasy);
  o.pixel_noise_sigma = 1.0;
  o.outlier_fraction = 0.1;
  const FeatureSequence s = SimulateFeatures(o);
  double sum2 = 0.0;
  size_t n_in = 0, n_out = 0, total = 0;
  for (size_t k = 0; k < s.frames.size(); ++k) {
    const GroundTruthState* g = s.StateAt(s.frames[k].t);
    const SE3 T_C_W = (g->T_W_B * s.cameras[0].T_B_C).Inverse();
    for (size_t i = 0; i < s.frames[k].features.size(); ++i) {
      const TrackedFeature& tf = s.frames[k].features[i];
      ++total;
      if (s.outlier[k][i]) {
        ++n_out;
        continue;
      }
      Vec2 uv;
      ASSERT_TRUE(s.cameras[0].camera.Project(T_C_W * s.landmarks[tf.id - 1].p_W, &uv));
      sum2 += (uv - tf.uv0).squaredNorm();
      ++n_in;
      // Normalized coordinates are those of the noisy pixel.
      Vec2 uv_back;
      ASSERT_TRUE(s.cameras[0].camera.DistortFromNormalized(tf.xy0, &uv_back));
      ASSERT_LT((uv_back - tf.uv0).norm(), 1e-6);
    }
  }
  EXPECT_NEAR(std::sqrt(sum2 / (2.0 * n_in)), 1.0, 0.03);
  EXPECT_NEAR(static_cast<double>(n_out) / total, 0.1, 0.01);
}

TEST(FeatureSim, SameSeedSameSequenceAndWritesFiles) {
  SimOptions o = Opts(TrajectoryKind::kEasy);
  o.duration_s = 3.0;
  o.pixel_noise_sigma = 0.5;
  const FeatureSequence a = SimulateFeatures(o), b = SimulateFeatures(o);
  ASSERT_EQ(a.frames.size(), b.frames.size());
  for (size_t k = 0; k < a.frames.size(); ++k) {
    ASSERT_EQ(a.frames[k].features.size(), b.frames[k].features.size());
    for (size_t i = 0; i < a.frames[k].features.size(); ++i)
      ASSERT_EQ(a.frames[k].features[i].uv0, b.frames[k].features[i].uv0);
  }
  const auto dir = test::ScratchDir();
  WriteFeatureSequence(a, dir.string());
  size_t obs = 0;
  for (const auto& f : a.frames) obs += f.features.size();
  std::ifstream in(dir / "mav0/features0/data.csv");
  std::string line;
  size_t lines = 0;
  while (std::getline(in, line)) ++lines;
  EXPECT_EQ(lines, obs + 1);
  EXPECT_TRUE(std::filesystem::exists(dir / "mav0/imu0/data.csv"));
  EXPECT_TRUE(std::filesystem::exists(dir / "mav0/cam1/sensor.yaml"));
  EXPECT_TRUE(std::filesystem::exists(dir / "mav0/features0/landmarks.csv"));
}

}  // namespace
}  // namespace dkvins::sim
