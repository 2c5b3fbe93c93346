// FeatureVelocity: image-plane velocities from the two frames before each frame (see its header).
#include "frontend/feature_velocity.h"

#include <gtest/gtest.h>

namespace dkvins::frontend {
namespace {

FeatureFrame FrameAt(double t_s, const std::vector<std::pair<FeatureId, Vec2>>& points) {
  FeatureFrame f;
  f.t = FromSeconds(t_s);
  for (const auto& [id, xy] : points) {
    TrackedFeature tf;
    tf.id = id;
    tf.xy0 = xy;
    tf.has_right = true;
    tf.xy1 = xy + Vec2(-0.1, 0.0);
    f.features.push_back(tf);
  }
  return f;
}

TEST(FeatureVelocity, NewTracksGetZeroThenTheBackwardThenTheLaggedDifference) {
  FeatureVelocity v;
  FeatureFrame f0 = FrameAt(0.00, {{1, Vec2(0.00, 0.0)}});
  v.Fill(&f0);
  EXPECT_EQ(f0.features[0].vel0, Vec2::Zero());
  FeatureFrame f1 = FrameAt(0.05, {{1, Vec2(0.01, 0.0)}, {2, Vec2(0.3, 0.3)}});
  v.Fill(&f1);
  EXPECT_TRUE(f1.features[0].vel0.isApprox(Vec2(0.2, 0.0)));  // only two positions: backward difference
  EXPECT_TRUE(f1.features[0].vel1.isApprox(Vec2(0.2, 0.0)));
  EXPECT_EQ(f1.features[1].vel0, Vec2::Zero());  // new id
  // Frame 2 moves faster, but its own (noisy) position does not enter its velocity.
  FeatureFrame f2 = FrameAt(0.10, {{1, Vec2(0.05, 0.0)}, {2, Vec2(0.3, 0.31)}});
  v.Fill(&f2);
  EXPECT_TRUE(f2.features[0].vel0.isApprox(Vec2(0.2, 0.0)));
  EXPECT_TRUE(f2.features[1].vel0.isApprox(Vec2(0.0, 0.2)));  // backward: its second position
  FeatureFrame f3 = FrameAt(0.15, {{1, Vec2(0.06, 0.0)}});
  v.Fill(&f3);
  EXPECT_TRUE(f3.features[0].vel0.isApprox(Vec2(0.8, 0.0)));  // (0.05 - 0.01) / 0.05
}

TEST(FeatureVelocity, ALostFrameOrATimeGoingBackRestartsTheTrack) {
  FeatureVelocity v;
  FeatureFrame a = FrameAt(0.00, {{1, Vec2(0.0, 0.0)}});
  FeatureFrame b = FrameAt(0.05, {{2, Vec2(0.0, 0.0)}});
  FeatureFrame c = FrameAt(0.10, {{1, Vec2(0.1, 0.0)}});  // id 1 missing in b: no velocity
  v.Fill(&a);
  v.Fill(&b);
  v.Fill(&c);
  EXPECT_EQ(c.features[0].vel0, Vec2::Zero());
  FeatureFrame back = FrameAt(0.05, {{1, Vec2(0.2, 0.0)}});
  v.Fill(&back);
  EXPECT_EQ(back.features[0].vel0, Vec2::Zero());
  EXPECT_TRUE(back.features[0].vel0.allFinite());
}

}  // namespace
}  // namespace dkvins::frontend
