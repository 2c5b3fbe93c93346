// The map builder end to end on a textured plane seen by a rectified stereo pair moving left:
// held-out frames (never trained on) are rendered close to their images. (The left image's
// first `disparity` columns have no match in the right one; later frames seed them.)
#include "map/map_builder.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "map/stereo_rectify.h"

namespace dkvins::map {
namespace {

TEST(MapBuilder, HeldOutViewsOfAStereoPlaneAreReconstructed) {
  const double fx = 100, baseline = 0.1, z = 0.5;  // disparity 20 px; 1 px shift = 5 mm of motion
  const int w = 96, h = 64, margin = 80;
  cv::Mat tex(h, w + 2 * margin, CV_8UC1);
  cv::RNG rng(5);
  rng.fill(tex, cv::RNG::UNIFORM, 0, 255);
  cv::GaussianBlur(tex, tex, cv::Size(0, 0), 2.0);
  cv::normalize(tex, tex, 20, 235, cv::NORM_MINMAX);
  const Pinhole k{fx, fx, 47.5, 31.5, w, h};
  std::vector<MapFrame> frames;
  for (int i = 0; i < 13; ++i) {
    const int shift = -6 * i;  // camera moves by shift * z / fx along x
    MapFrame f;
    f.t = i * 50'000'000;
    f.T_W_C = SE3(Quat::Identity(), Vec3(shift * z / fx, 0, 0));
    f.left = tex(cv::Rect(margin + shift, 0, w, h)).clone();
    f.right = tex(cv::Rect(margin + shift + 20, 0, w, h)).clone();
    f.image = ImageFromMat(f.left);
    f.held_out = i == 2 || i == 5;
    frames.push_back(f);
  }
  MapBuildOptions o;
  o.seed.num_disparities = 32;
  o.seed.grid_step = 2;
  o.train.iterations = 100;
  o.train.densify_from = 50;
  o.train.densify_until = 100;
  o.train.densify_every = 50;
  const MapBuildResult r = BuildMap(frames, k, baseline, o);
  EXPECT_GT(r.seeded, 500u);
  EXPECT_EQ(r.held_out.frames, 2);
  // Measured: 25.6 dB from the seeds alone, 31.3 dB after 100 iterations.
  EXPECT_GT(r.held_out.psnr, 28.0);
  EXPECT_GT(r.held_out.ssim, 0.8);
  EXPECT_GT(r.training.psnr, 25.0);
}

}  // namespace
}  // namespace dkvins::map
