// Loop deformation: splats move rigidly with their seeding keyframe, so a view from the
// corrected keyframe pose renders what the old pose rendered; unseeded splats stay.
#include "map/loop_deformation.h"

#include <gtest/gtest.h>

#include <map>

#include "core/error.h"
#include "map/rasterizer.h"

namespace dkvins::map {
namespace {

TEST(MapLoopDeformation, RenderFromCorrectedPoseEqualsRenderFromOldPose) {
  GaussianSet set;
  for (int i = 0; i < 12; ++i) {
    Gaussian g = MakeGaussian(Vec3(0.1 * (i % 4) - 0.15, 0.1 * (i / 4) - 0.1, 2.0 + 0.05 * i), 0.05, 0.7, 0.1 + 0.07 * i);
    g.p[kLogScale] += 0.3;  // anisotropic, so the rotation matters
    g.set_rotation(Quat(Eigen::AngleAxisd(0.1 * i, Vec3::UnitZ())));
    g.seed_keyframe = 0;
    set.gaussians.push_back(g);
  }
  const SE3 old_pose = SE3::Identity();
  const SE3 new_pose(Quat(Eigen::AngleAxisd(0.3, Vec3(0.2, 1, 0.1).normalized())), Vec3(0.5, -0.2, 0.3));
  View before, after;
  before.pinhole = after.pinhole = {40, 40, 23.5, 15.5, 48, 32};
  before.T_C_W = old_pose.Inverse();
  after.T_C_W = new_pose.Inverse();
  const Image expected = Render(set, before, RasterOptions{}).image;
  GaussianSet moved = set;
  EXPECT_EQ(DeformWithKeyframes({old_pose}, {new_pose}, &moved), set.size());
  const Image got = Render(moved, after, RasterOptions{}).image;
  ASSERT_TRUE(got.SameShape(expected));
  double max_diff = 0;
  for (size_t i = 0; i < got.data.size(); ++i) max_diff = std::max(max_diff, std::abs(got.data[i] - expected.data[i]));
  EXPECT_LT(max_diff, 1e-9);
  EXPECT_GT(std::abs(moved.gaussians[0].mean().x() - set.gaussians[0].mean().x()), 0.1);
}

// With view-dependent colour the move also turns each splat's SH bands (degree 3, RGB): seen
// from the moved camera, the moved map looks exactly as before.
TEST(MapLoopDeformation, ShColourTurnsWithTheSplatsSoTheMovedViewRendersTheSame) {
  GaussianSet set;
  set.channels = 3;
  set.sh_degree = 3;
  for (int i = 0; i < 12; ++i) {
    Gaussian g = MakeGaussian(Vec3(0.3 * (i % 4) - 0.45, 0.25 * (i / 4) - 0.25, 1.2 + 0.05 * i), 0.06, 0.7, 0.5);
    g.seed_keyframe = 0;
    g.sh_rest.resize(set.RestStride());
    for (size_t k = 0; k < g.sh_rest.size(); ++k) g.sh_rest[k] = 0.15 * std::sin(1.7 * k + i);
    set.gaussians.push_back(g);
  }
  const SE3 old_pose = SE3::Identity();
  const SE3 new_pose(Quat(Eigen::AngleAxisd(0.8, Vec3(0.2, 1, 0.1).normalized())), Vec3(0.5, -0.2, 0.3));
  View before, after;
  before.pinhole = after.pinhole = {40, 40, 23.5, 15.5, 48, 32};
  before.T_C_W = old_pose.Inverse();
  after.T_C_W = new_pose.Inverse();
  const Image expected = Render(set, before, RasterOptions{}).image;
  GaussianSet moved = set;
  DeformWithKeyframes({old_pose}, {new_pose}, &moved);
  const Image got = Render(moved, after, RasterOptions{}).image;
  double max_diff = 0;
  for (size_t i = 0; i < got.data.size(); ++i) max_diff = std::max(max_diff, std::abs(got.data[i] - expected.data[i]));
  EXPECT_LT(max_diff, 1e-9);
  // Without turning the bands the colours differ (the test can fail).
  GaussianSet unturned = moved;
  for (size_t i = 0; i < set.size(); ++i) unturned.gaussians[i].sh_rest = set.gaussians[i].sh_rest;
  const Image wrong = Render(unturned, after, RasterOptions{}).image;
  double wrong_diff = 0;
  for (size_t i = 0; i < got.data.size(); ++i) wrong_diff = std::max(wrong_diff, std::abs(wrong.data[i] - expected.data[i]));
  EXPECT_GT(wrong_diff, 1e-2);
}

TEST(MapLoopDeformation, UnseededSplatsStayAndMismatchedPoseListsAreAnError) {
  GaussianSet set;
  set.gaussians.push_back(MakeGaussian(Vec3(1, 2, 3), 0.1, 0.5, 0.5));  // seed_keyframe -1
  const SE3 shift(Quat::Identity(), Vec3(1, 0, 0));
  EXPECT_EQ(DeformWithKeyframes({SE3()}, {shift}, &set), 0u);
  EXPECT_EQ(set.gaussians[0].mean(), Vec3(1, 2, 3));
  EXPECT_THROW(DeformWithKeyframes({SE3()}, {}, &set), Error);
}

// The observers rule: a splat seen by two keyframes with weights 1 and 3 moves by the weighted
// blend of their corrections (not by its seeding keyframe's), a splat no keyframe sees moves with
// its seeding keyframe, and each keyframe moves by the blend of the corrections of what it sees.
TEST(MapLoopDeformation, ObserversRuleBlendsTheCorrectionsOfTheKeyframesThatSeeASplat) {
  GaussianSet set;
  for (int i = 0; i < 3; ++i) {
    Gaussian g = MakeGaussian(Vec3(0.1 * i, 0, 2), 0.05, 0.7, 0.5);
    g.seed_keyframe = 0;
    set.gaussians.push_back(g);
  }
  const std::vector<SE3> old_poses = {SE3::Identity(), SE3(Quat::Identity(), Vec3(1, 0, 0))};
  const std::vector<SE3> new_poses = {SE3(Quat::Identity(), Vec3(0, 0.004, 0)) * old_poses[0],
                                      SE3(Quat::Identity(), Vec3(0, -0.004, 0)) * old_poses[1]};
  // Splat 0: seen by both (1 : 3); splat 1: by keyframe 1 only; splat 2: by none.
  const Contributions c = {{{0, 1.0f}}, {{0, 3.0f}, {1, 1.0f}}};
  GaussianSet moved = set;
  const ObserverDeformation d = DeformWithObservers(old_poses, new_poses, c, &moved);
  EXPECT_EQ(d.moved, 3u);
  EXPECT_NEAR(moved.gaussians[0].mean().y(), 0.25 * 0.004 - 0.75 * 0.004, 1e-12);
  EXPECT_NEAR(moved.gaussians[1].mean().y(), -0.004, 1e-12);
  EXPECT_NEAR(moved.gaussians[2].mean().y(), 0.004, 1e-12);  // its seeding keyframe 0's correction
  ASSERT_EQ(d.keyframe_poses.size(), 2u);
  EXPECT_NEAR(d.keyframe_poses[0].t().y(), -0.002, 1e-12);  // sees only splat 0
  EXPECT_NEAR(d.keyframe_poses[1].t().y(), (3 * -0.002 + 1 * -0.004) / 4.0, 1e-12);
  EXPECT_NEAR(d.keyframe_poses[1].t().x(), 1.0, 1e-12);
  EXPECT_THROW(DeformWithObservers(old_poses, new_poses, {{}}, &moved), Error);
  // A second round: splats take their observers' keyframe blends (-0.002, -0.0025), the keyframes
  // the blend of those.
  GaussianSet smoothed = set;
  const ObserverDeformation d2 = DeformWithObservers(old_poses, new_poses, c, &smoothed, 2);
  EXPECT_NEAR(smoothed.gaussians[0].mean().y(), (1 * -0.002 + 3 * -0.0025) / 4, 1e-12);
  EXPECT_NEAR(smoothed.gaussians[1].mean().y(), -0.0025, 1e-12);
  EXPECT_NEAR(smoothed.gaussians[2].mean().y(), 0.004, 1e-12);
  EXPECT_NEAR(d2.keyframe_poses[1].t().y(), (3 * -0.002375 + 1 * -0.0025) / 4, 1e-12);
  EXPECT_THROW(DeformWithObservers(old_poses, new_poses, c, &smoothed, 0), Error);
}

// The contribution weights are the blending weights a_i T_i summed over the pixels: a large
// opaque splat in front takes most of the weight of the one behind it, and a splat behind the
// camera gets none.
TEST(MapLoopDeformation, ContributionWeightsFollowTheBlendingWeights) {
  GaussianSet set;
  set.gaussians.push_back(MakeGaussian(Vec3(0, 0, 1.0), 0.1, 0.99, 0.5));    // in front, 4 px sigma
  set.gaussians.push_back(MakeGaussian(Vec3(0, 0, 2.0), 0.05, 0.99, 0.5));   // behind it, 1 px
  set.gaussians.push_back(MakeGaussian(Vec3(0, 0, -2.0), 0.05, 0.99, 0.5));  // behind the camera
  View v;
  v.pinhole = {40, 40, 23.5, 15.5, 48, 32};
  auto weights = [&](const GaussianSet& s) {
    std::map<int, double> w;
    const Contributions c = ContributionWeights(s, {v}, RasterOptions{});
    EXPECT_EQ(c.size(), 1u);
    for (const auto& [i, x] : c.at(0)) w[i] = x;
    return w;
  };
  std::map<int, double> w = weights(set);
  GaussianSet alone;
  alone.gaussians.push_back(set.gaussians[1]);
  const double w_alone = weights(alone)[0];
  EXPECT_GT(w[0], 2 * M_PI * 16 * 0.5);  // ~2 pi sigma^2 of a nearly opaque footprint
  EXPECT_GT(w_alone, 2 * M_PI * 1 * 0.5);
  EXPECT_LT(w.count(1) ? w[1] : 0.0, 0.2 * w_alone);
  EXPECT_EQ(w.count(2), 0u);
}

}  // namespace
}  // namespace dkvins::map
