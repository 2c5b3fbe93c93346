// Triangulation over clones: exact without noise, close with pixel noise, and the failure
// cases (no parallax, behind the cameras) refused with a reason.
#include "filter/feature_triangulation.h"

#include <random>

#include <gtest/gtest.h>

namespace dkvins::filter {
namespace {

std::vector<SE3> Cameras(int n, double step) {
  std::vector<SE3> T;
  for (int i = 0; i < n; ++i) T.emplace_back(Mat3(so3::Exp(Vec3(0, 0.02 * i, 0))), Vec3(step * i, 0.01 * i, 0));
  return T;
}

std::vector<Vec2> Observe(const std::vector<SE3>& T_W_C, const Vec3& p_W, double noise, std::mt19937& rng) {
  std::normal_distribution<double> g(0, noise);
  std::vector<Vec2> xy;
  for (const auto& T : T_W_C) {
    const Vec3 p = T.Inverse() * p_W;
    xy.push_back(p.head<2>() / p.z() + Vec2(g(rng), g(rng)));
  }
  return xy;
}

TEST(FeatureTriangulation, RecoversThePointExactlyWithoutNoise) {
  std::mt19937 rng(1);
  const auto T = Cameras(5, 0.1);
  const Vec3 p(0.4, -0.3, 4.0);
  const Triangulation t = TriangulateFeature(T, Observe(T, p, 0, rng), TriangulationOptions{});
  ASSERT_TRUE(t.ok) << t.why;
  EXPECT_LT((t.p_W - p).norm(), 1e-9);
  EXPECT_LT(t.rms, 1e-10);
}

TEST(FeatureTriangulation, WithOnePixelNoiseIsWithinTheExpectedDepthError) {
  std::mt19937 rng(2);
  const auto T = Cameras(8, 0.1);  // 0.7 m baseline at 4 m
  const Vec3 p(0.4, -0.3, 4.0);
  const Triangulation t = TriangulateFeature(T, Observe(T, p, 1.0 / 460, rng), TriangulationOptions{});
  ASSERT_TRUE(t.ok) << t.why;
  EXPECT_LT((t.p_W - p).norm(), 0.1);
}

TEST(FeatureTriangulation, RefusesRaysWithoutParallaxAndPointsBehind) {
  std::mt19937 rng(3);
  const auto T = Cameras(5, 0.0001);
  const Triangulation t = TriangulateFeature(T, Observe(T, Vec3(0, 0, 10), 0, rng), TriangulationOptions{});
  EXPECT_FALSE(t.ok);
  EXPECT_STREQ(t.why, "too little parallax");
  EXPECT_TRUE(t.low_parallax);  // may succeed later, with more motion
  const auto T2 = Cameras(5, 0.2);
  std::vector<Vec2> xy = Observe(T2, Vec3(0.3, 0, 3), 0, rng);
  xy[4] = Vec2(5.0, 3.0);  // an outlier far off
  const Triangulation t2 = TriangulateFeature(T2, xy, TriangulationOptions{});
  EXPECT_FALSE(t2.ok);
  EXPECT_FALSE(t2.low_parallax);
  EXPECT_FALSE(TriangulateFeature({SE3()}, {Vec2::Zero()}, TriangulationOptions{}).ok);
}

}  // namespace
}  // namespace dkvins::filter
