// The LK starts and the bounds test that the KLT and the matching trackers share (lk_flow.h).
#include <cmath>
#include <limits>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "frontend/lk_flow.h"

namespace dkvins::frontend {
namespace {

// A 512x512 equidistant (Kannala-Brandt) lens with a 190 deg field of view, TUM-VI-like.
Camera Fisheye() {
  CameraIntrinsics k;
  k.width = 512;
  k.height = 512;
  k.fx = k.fy = 150.0;
  k.cx = k.cy = 255.5;
  k.distortion = DistortionModel::kEquidistant;
  k.coeffs = {0.0, 0.0, 0.0, 0.0};
  return Camera(k);
}

TEST(LkStart, ProjectRotatedIsTheRotatedRayThroughTheModel) {
  const Camera cam;  // EuRoC cam0 intrinsics and distortion
  const Mat3 R = so3::Exp(Vec3(0.02, -0.03, 0.01));
  const Vec2 xy(0.1, -0.05);
  cv::Point2f uv;
  ASSERT_TRUE(ProjectRotated(R, xy, cam, &uv));
  Vec2 expected;
  ASSERT_TRUE(cam.Project(R * Vec3(xy.x(), xy.y(), 1.0), &expected));
  EXPECT_FLOAT_EQ(uv.x, static_cast<float>(expected.x()));
  EXPECT_FLOAT_EQ(uv.y, static_cast<float>(expected.y()));
}

TEST(LkStart, ProjectRotatedLeavesTheStartAloneOutsideTheImage) {
  const Camera cam;
  cv::Point2f uv(7.f, 9.f);
  // 0.9 rad about y sends the optical axis past the right edge of the 752 px image (u ~ 794).
  EXPECT_FALSE(ProjectRotated(so3::Exp(Vec3(0.0, 0.9, 0.0)), Vec2(0.0, 0.0), cam, &uv));
  EXPECT_EQ(uv, cv::Point2f(7.f, 9.f));
  // Behind a pinhole camera: no projection at all.
  EXPECT_FALSE(ProjectRotated(so3::Exp(Vec3(0.0, M_PI, 0.0)), Vec2(0.0, 0.0), cam, &uv));
}

TEST(LkStart, ProjectRotatedFollowsAFisheyeRayPast90Degrees) {
  const Camera cam = Fisheye();
  cv::Point2f uv;
  // The optical axis turned by 93 deg is still inside a 190 deg lens.
  ASSERT_TRUE(ProjectRotated(so3::Exp(Vec3(0.0, 93.0 * M_PI / 180.0, 0.0)), Vec2(0.0, 0.0), cam, &uv));
  EXPECT_NEAR(uv.x, 255.5 + 150.0 * 93.0 * M_PI / 180.0, 1e-3);  // r = f * theta
  EXPECT_NEAR(uv.y, 255.5, 1e-3);
}

TEST(LkStart, InsideBorderKeepsTheBorderOnEverySide) {
  const Camera cam;  // 752x480
  const double b = 4.0;
  EXPECT_TRUE(InsideBorder(cv::Point2f(4.f, 4.f), cam, b));
  EXPECT_TRUE(InsideBorder(cv::Point2f(747.f, 475.f), cam, b));  // width - 1 - b, height - 1 - b
  EXPECT_FALSE(InsideBorder(cv::Point2f(3.9f, 100.f), cam, b));
  EXPECT_FALSE(InsideBorder(cv::Point2f(100.f, 3.9f), cam, b));
  EXPECT_FALSE(InsideBorder(cv::Point2f(747.1f, 100.f), cam, b));
  EXPECT_FALSE(InsideBorder(cv::Point2f(100.f, 475.1f), cam, b));
  EXPECT_FALSE(InsideBorder(cv::Point2f(std::numeric_limits<float>::quiet_NaN(), 100.f), cam, b));
  EXPECT_FALSE(InsideBorder(cv::Point2f(100.f, std::numeric_limits<float>::infinity()), cam, b));
}

// A smooth random texture and its copy moved right by `shift` whole pixels (exact: no resampling).
std::pair<cv::Mat, cv::Mat> ShiftedTexturePair(int shift) {
  cv::Mat noise(320, 400, CV_8UC1);
  cv::setRNGSeed(7);
  cv::randu(noise, 0, 255);
  cv::Mat smooth;
  cv::GaussianBlur(noise, smooth, cv::Size(0, 0), 2.0);
  cv::normalize(smooth, smooth, 0, 255, cv::NORM_MINMAX);
  const cv::Rect crop(40, 40, 320, 240);
  return {smooth(crop).clone(), smooth(crop - cv::Point(shift, 0)).clone()};
}

std::vector<cv::Point2f> InteriorGrid() {
  std::vector<cv::Point2f> p;
  for (int y = 60; y <= 180; y += 30)
    for (int x = 80; x <= 240; x += 40) p.emplace_back(static_cast<float>(x), static_cast<float>(y));
  return p;
}

TEST(FollowLkSeeded, SeedsAreSearchedOnTheFineLevelsAndFailedOnesFallBackToTheGuess) {
  const int shift = 25;  // beyond one level's reach (21 px window) from a zero-motion guess
  const auto [from_img, to_img] = ShiftedTexturePair(shift);
  FrontendOptions opt;
  const std::vector<cv::Point2f> from = InteriorGrid();
  const size_t n = from.size();
  std::vector<cv::Point2f> exact(n), off_image(n, cv::Point2f(-100.f, -100.f));
  for (size_t i = 0; i < n; ++i) exact[i] = from[i] + cv::Point2f(shift, 0.f);
  const auto run = [&](int pyramid_levels, const std::vector<cv::Point2f>& seed, bool seeded) {
    opt.pyramid_levels = pyramid_levels;
    const std::vector<cv::Mat> a = BuildLkPyramid(from_img, opt), b = BuildLkPyramid(to_img, opt);
    std::vector<cv::Point2f> to = from;  // the guess: no motion
    const std::vector<char> ok = FollowLkSeeded(a, b, from, seed, std::vector<char>(n, seeded), &to, opt, true, 0);
    int good = 0;
    for (size_t i = 0; i < n; ++i) good += ok[i] && std::hypot(to[i].x - exact[i].x, to[i].y - exact[i].y) < 0.05;
    return good;
  };
  const int all = static_cast<int>(n);
  // Without a pyramid the guess is out of reach, a good seed is not.
  EXPECT_LT(run(0, exact, false), all / 4);
  EXPECT_EQ(run(0, exact, true), all);
  // A seed off the image fails; the full pyramid from the guess then finds the motion, as it
  // does for unseeded points.
  const int unseeded = run(3, exact, false);
  EXPECT_GE(unseeded, all * 3 / 4);
  EXPECT_EQ(run(3, off_image, true), unseeded);
  EXPECT_LT(run(0, off_image, true), all / 4);
}

}  // namespace
}  // namespace dkvins::frontend
