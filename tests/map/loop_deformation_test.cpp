// Loop deformation: splats move rigidly with their seeding keyframe, so a view from the
// corrected keyframe pose renders what the old pose rendered; unseeded splats stay.
#include "map/loop_deformation.h"

#include <gtest/gtest.h>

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

TEST(MapLoopDeformation, UnseededSplatsStayAndMismatchedPoseListsAreAnError) {
  GaussianSet set;
  set.gaussians.push_back(MakeGaussian(Vec3(1, 2, 3), 0.1, 0.5, 0.5));  // seed_keyframe -1
  const SE3 shift(Quat::Identity(), Vec3(1, 0, 0));
  EXPECT_EQ(DeformWithKeyframes({SE3()}, {shift}, &set), 0u);
  EXPECT_EQ(set.gaussians[0].mean(), Vec3(1, 2, 3));
  EXPECT_THROW(DeformWithKeyframes({SE3()}, {}, &set), Error);
}

}  // namespace
}  // namespace dkvins::map
