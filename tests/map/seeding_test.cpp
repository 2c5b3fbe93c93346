// Stereo seeding: SGBM disparity of a rendered textured plane, seeds back-projected onto it,
// pixels the map already explains left alone; stereo rectification of an EuRoC-like pair.
#include "map/seeding.h"

#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

#include "map/rasterizer.h"
#include "map/stereo_rectify.h"

namespace dkvins::map {
namespace {

// A fronto-parallel plane at depth z with a random blob texture, seen by a rectified pair.
void PlanePair(double fx, double baseline, double z, cv::Mat* left, cv::Mat* right) {
  const int w = 160, h = 96, margin = 40;
  cv::Mat tex(h, w + 2 * margin, CV_8UC1);
  cv::RNG rng(3);
  rng.fill(tex, cv::RNG::UNIFORM, 0, 255);
  cv::GaussianBlur(tex, tex, cv::Size(0, 0), 1.2);
  cv::normalize(tex, tex, 0, 255, cv::NORM_MINMAX);
  const int d = static_cast<int>(std::lround(fx * baseline / z));
  *left = tex(cv::Rect(margin, 0, w, h)).clone();
  *right = tex(cv::Rect(margin + d, 0, w, h)).clone();  // right(x - d) = left(x)
}

TEST(MapSeeding, SeedsLieOnTheStereoPlaneWithImageIntensity) {
  const double fx = 100, baseline = 0.1, z = 0.5;  // disparity 20 px
  cv::Mat left, right;
  PlanePair(fx, baseline, z, &left, &right);
  SeedOptions o;
  o.num_disparities = 32;
  o.grid_step = 4;
  const cv::Mat disparity = StereoDisparity(left, right, o);
  const Image image = ImageFromMat(left);
  SeedInput in;
  in.disparity = &disparity;
  in.image = &image;
  in.pinhole = {fx, fx, 79.5, 47.5, 160, 96};
  in.baseline = baseline;
  in.T_W_C = SE3(Quat::Identity(), Vec3(1, 2, 3));
  in.keyframe = 7;
  const std::vector<Gaussian> seeds = SeedFromStereo(in, o);
  ASSERT_GT(seeds.size(), 300u);  // most of the 40 x 24 grid right of the search range
  int on_plane = 0;
  for (const Gaussian& g : seeds) {
    on_plane += std::abs(g.mean().z() - (3 + z)) < 0.02;
    EXPECT_EQ(g.seed_keyframe, 7);
    EXPECT_GT(g.scale().x(), 0.5 * 4 * z / fx * 0.4);
    EXPECT_LT(g.scale().x(), 4 * z / fx * 2.0);
  }
  EXPECT_GT(on_plane, 0.9 * seeds.size());
  // Colour: the image intensity at the seed's pixel.
  const Gaussian& g = seeds[seeds.size() / 2];
  const Vec3 p = g.mean() - Vec3(1, 2, 3);
  const int x = static_cast<int>(std::lround(fx * p.x() / p.z() + 79.5)), y = static_cast<int>(std::lround(fx * p.y() / p.z() + 47.5));
  EXPECT_NEAR(g.colour(0), image.at(0, y, x), 1e-9);
}

TEST(MapSeeding, PixelsTheMapExplainsAreNotSeededAgain) {
  cv::Mat left, right;
  PlanePair(100, 0.1, 0.5, &left, &right);
  SeedOptions o;
  o.num_disparities = 32;
  const cv::Mat disparity = StereoDisparity(left, right, o);
  const Image image = ImageFromMat(left);
  SeedInput in;
  in.disparity = &disparity;
  in.image = &image;
  in.pinhole = {100, 100, 79.5, 47.5, 160, 96};
  in.baseline = 0.1;
  const size_t all = SeedFromStereo(in, o).size();
  Image coverage(160, 96, 1, 1.0);  // fully covered and matching on the left half only
  for (int y = 0; y < 96; ++y)
    for (int x = 80; x < 160; ++x) coverage.at(0, y, x) = 0.0;
  in.rendered = &image;
  in.coverage = &coverage;
  const size_t fresh = SeedFromStereo(in, o).size();
  EXPECT_GT(fresh, 0u);
  EXPECT_LT(fresh, all * 0.75);
}

TEST(MapSeeding, BadInputIsAnErrorNotACrash) {
  const cv::Mat a(10, 10, CV_8UC1, cv::Scalar(0)), b(10, 12, CV_8UC1, cv::Scalar(0));
  EXPECT_THROW(StereoDisparity(a, b, SeedOptions{}), Error);
  SeedInput in;
  EXPECT_THROW(SeedFromStereo(in, SeedOptions{}), Error);
  SeedOptions bad;
  bad.num_disparities = 20;
  EXPECT_FALSE(bad.Check().empty());
}

TEST(MapStereoRectify, EurocLikePairGivesBaselineAndHalfResolutionPinhole) {
  CameraCalibration left, right;
  CameraIntrinsics k;  // EuRoC cam0 defaults
  left.camera = Camera(k);
  right.camera = Camera(k);
  right.T_B_C = SE3(Quat(Eigen::AngleAxisd(0.01, Vec3::UnitY())), Vec3(0.11, 0.001, 0));
  const StereoRectifier r = MakeStereoRectifier(left, right, 0.5);
  EXPECT_NEAR(r.baseline, 0.11, 1e-3);
  EXPECT_EQ(r.pinhole.width, 376);
  EXPECT_EQ(r.pinhole.height, 240);
  EXPECT_GT(r.pinhole.fx, 150);
  EXPECT_LT(r.pinhole.fx, 260);
  const cv::Mat img(480, 752, CV_8UC1, cv::Scalar(128));
  cv::Mat l, rr;
  RectifyPair(r, img, img, &l, &rr);
  EXPECT_EQ(l.cols, 376);
  EXPECT_EQ(rr.rows, 240);
  k.distortion = DistortionModel::kEquidistant;
  k.coeffs = {0.01, 0.0, 0.0, 0.0};
  left.camera = Camera(k);
  EXPECT_THROW(MakeStereoRectifier(left, right, 0.5), ConfigError);
}

}  // namespace
}  // namespace dkvins::map
