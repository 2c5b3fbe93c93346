// Rendered depth: a wall of opaque splats at a known depth renders that depth where it covers
// the image and 0 (no depth) where nothing is rendered; CompareDepth counts and medians.
#include "map/depth_render.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace dkvins::map {
namespace {

TEST(MapDepthRender, WallOfSplatsRendersItsDepthAndNothingBesideIt) {
  GaussianSet set;
  for (int iy = -16; iy <= 16; ++iy)
    for (int ix = 0; ix <= 24; ++ix)  // covers the right half of the image only
      set.gaussians.push_back(MakeGaussian(Vec3(0.05 * ix, 0.05 * iy, 2.0), 0.04, 0.95, 0.5));
  View v;
  v.pinhole = {40, 40, 23.5, 15.5, 48, 32};
  v.T_C_W = SE3::Identity();
  const std::vector<double> depth = RenderDepth(set, v, RasterOptions{});
  ASSERT_EQ(depth.size(), 48u * 32u);
  EXPECT_NEAR(depth[16 * 48 + 30], 2.0, 1e-6);  // inside the wall
  EXPECT_EQ(depth[16 * 48 + 2], 0.0);           // left of it: nothing rendered

  std::vector<double> truth(depth.size(), 2.1);
  truth[0] = 0;  // no truth there
  const DepthError e = CompareDepth(depth, truth);
  EXPECT_GT(e.pixels, 300);
  EXPECT_NEAR(e.median_abs_m, 0.1, 1e-6);
  EXPECT_NEAR(e.median_rel, 0.1 / 2.1, 1e-6);
  EXPECT_GT(e.coverage, 0.3);
  EXPECT_LT(e.coverage, 0.8);
  EXPECT_THROW(CompareDepth(depth, {}), Error);
}

}  // namespace
}  // namespace dkvins::map
