// dkvins' own pyramidal LK (lk_core.h) against known motions of a real image and against
// cv::calcOpticalFlowPyrLK, its failure cases, and its two kernel sets (AVX2, portable).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "frontend/frontend_options.h"
#include "frontend/lk_core.h"
#include "frontend/lk_core_kernels.h"
#include "support/test_paths.h"

namespace dkvins::frontend {
namespace {

namespace fs = std::filesystem;

// The first left image of the EuRoC V1_01 slice (752x480, a textured room).
cv::Mat EurocImage() {
  const fs::path dir = test::SharedDir() / "data/euroc_v101_micro/mav0/cam0/data";
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".png") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files.empty() ? cv::Mat() : cv::imread(files.front().string(), cv::IMREAD_GRAYSCALE);
}

std::vector<cv::Mat> Pyramid(const cv::Mat& img, int win, int levels, bool derivatives = true) {
  std::vector<cv::Mat> pyr;
  cv::buildOpticalFlowPyramid(img, pyr, cv::Size(win, win), levels, derivatives);
  return pyr;
}

// img moved by the affine map M (2x3, point p goes to M [p; 1]), resampled with Lanczos.
cv::Mat Warp(const cv::Mat& img, const cv::Matx23d& M) {
  cv::Mat out;
  cv::warpAffine(img, out, cv::Mat(M), img.size(), cv::INTER_LANCZOS4, cv::BORDER_REFLECT_101);
  return out;
}

cv::Point2f Apply(const cv::Matx23d& M, const cv::Point2f& p) {
  return cv::Point2f(static_cast<float>(M(0, 0) * p.x + M(0, 1) * p.y + M(0, 2)),
                     static_cast<float>(M(1, 0) * p.x + M(1, 1) * p.y + M(1, 2)));
}

// Shi-Tomasi corners at least `margin` px inside.
std::vector<cv::Point2f> Corners(const cv::Mat& img, int margin) {
  std::vector<cv::Point2f> c, out;
  cv::goodFeaturesToTrack(img, c, 300, 0.01, 12);
  for (const auto& p : c)
    if (p.x >= margin && p.y >= margin && p.x < img.cols - margin && p.y < img.rows - margin) out.push_back(p);
  return out;
}

struct LkRun {
  std::vector<cv::Point2f> pts;
  std::vector<uint8_t> status;
};

LkRun Own(const std::vector<cv::Mat>& a, const std::vector<cv::Mat>& b, const std::vector<cv::Point2f>& from,
        const std::vector<cv::Point2f>& guess, const LkParams& p, LkKernels k = LkKernels::kAuto) {
  LkRun r;
  r.pts = guess;
  r.status = TrackLkPyramid(a, b, from, &r.pts, p, k);
  return r;
}

LkRun OpenCv(const std::vector<cv::Mat>& a, const std::vector<cv::Mat>& b, const std::vector<cv::Point2f>& from,
           const std::vector<cv::Point2f>& guess, const LkParams& p) {
  LkRun r;
  r.pts = guess;
  std::vector<uchar> st;
  cv::calcOpticalFlowPyrLK(a, b, from, r.pts, st, cv::noArray(), cv::Size(p.window, p.window), p.max_level,
                           cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, p.max_iterations, p.epsilon),
                           cv::OPTFLOW_USE_INITIAL_FLOW, p.min_eig_threshold);
  r.status.assign(st.begin(), st.end());
  return r;
}

double Distance(const cv::Point2f& a, const cv::Point2f& b) { return std::hypot(a.x - b.x, a.y - b.y); }

LkParams Params(int window, int levels, int iterations, double epsilon) {
  LkParams p;
  p.window = window;
  p.max_level = levels;
  p.max_iterations = iterations;
  p.epsilon = epsilon;
  return p;
}

// The known motions: subpixel shifts (one beyond the finest level's reach) and a small rotation.
std::vector<cv::Matx23d> Motions(const cv::Mat& img) {
  const cv::Matx23d rot(cv::getRotationMatrix2D(cv::Point2f(img.cols * 0.5f, img.rows * 0.5f), 0.2, 1.0));
  return {cv::Matx23d(1, 0, 0.375, 0, 1, -0.21875), cv::Matx23d(1, 0, 2.625, 0, 1, 1.46875),
          cv::Matx23d(1, 0, -11.28125, 0, 1, 6.71875),
          cv::Matx23d(rot(0, 0), rot(0, 1), rot(0, 2) + 0.40625, rot(1, 0), rot(1, 1), rot(1, 2) - 0.3125)};
}

TEST(LkCore, RecoversKnownShiftsAndRotationOfARealImageAndAgreesWithOpenCv) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro");
  cv::Mat img = EurocImage();
  ASSERT_FALSE(img.empty());
  // Blurred by 1 px: LK samples bilinearly, which biases subpixel shifts of the raw (sharp) image
  // towards whole pixels by ~0.02 px, OpenCV's LK as much (0.047 px at the 95th percentile).
  cv::GaussianBlur(img, img, cv::Size(0, 0), 1.0);
  const std::vector<cv::Point2f> from = Corners(img, 30);
  ASSERT_GE(from.size(), 100u);
  // The library's defaults, their 15 px window, and the shipped configs' stop (10 iterations,
  // 0.03 px: the truth is not asked of it, the step it stops at may be 0.03 px).
  for (const LkParams& p : {Params(21, 3, 30, 0.01), Params(15, 3, 30, 0.01), Params(15, 3, 10, 0.03)}) {
    const std::vector<cv::Mat> a = Pyramid(img, p.window, p.max_level);
    for (const cv::Matx23d& M : Motions(img)) {
      SCOPED_TRACE(::testing::Message() << "window " << p.window << ", motion " << cv::Mat(M));
      const std::vector<cv::Mat> b = Pyramid(Warp(img, M), p.window, p.max_level);
      const LkRun own = Own(a, b, from, from, p), ref = OpenCv(a, b, from, from, p);
      size_t near_truth = 0, near_cv = 0, same_status = 0;
      for (size_t i = 0; i < from.size(); ++i) {
        near_truth += own.status[i] && Distance(own.pts[i], Apply(M, from[i])) <= 0.05;
        near_cv += Distance(own.pts[i], ref.pts[i]) <= 0.05;
        same_status += own.status[i] == ref.status[i];
      }
      const double n = static_cast<double>(from.size());
      if (p.epsilon <= 0.01) {
        EXPECT_GE(near_truth / n, 0.95) << near_truth << " of " << from.size() << " within 0.05 px of the truth";
      }
      EXPECT_GE(near_cv / n, 0.95) << near_cv << " of " << from.size() << " within 0.05 px of OpenCV";
      EXPECT_GE(same_status / n, 0.98) << same_status << " of " << from.size() << " with OpenCV's status";
    }
  }
}

// The stops (the iteration count, the step length, the half step when the steps oscillate) are
// OpenCV's: on a dense grid over the real image, weak texture included (where Gauss-Newton
// oscillates), the points agree with OpenCV's to 0.001 px (OpenCV sums in float, dkvins in
// integers: they differ by ~1e-4 px at most).
TEST(LkCore, StopsWhereOpenCvStops) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro");
  cv::Mat img = EurocImage();
  ASSERT_FALSE(img.empty());
  cv::GaussianBlur(img, img, cv::Size(0, 0), 1.0);
  std::vector<cv::Point2f> from;
  for (int y = 30; y < img.rows - 30; y += 5)
    for (int x = 30; x < img.cols - 30; x += 5) from.emplace_back(x + 0.3f, y + 0.6f);
  for (const cv::Matx23d& M : {Motions(img)[1], Motions(img)[3]}) {
    const std::vector<cv::Mat> a = Pyramid(img, 21, 3), b = Pyramid(Warp(img, M), 21, 3);
    for (const LkParams& p : {Params(21, 3, 1, 0.01), Params(21, 3, 2, 0.01), Params(15, 3, 10, 0.03),
                              Params(21, 3, 30, 0.01)}) {
      const LkRun own = Own(a, b, from, from, p), ref = OpenCv(a, b, from, from, p);
      size_t both = 0, agree = 0;
      for (size_t i = 0; i < from.size(); ++i) {
        if (!own.status[i] || !ref.status[i]) continue;
        ++both;
        agree += Distance(own.pts[i], ref.pts[i]) <= 1e-3;
      }
      EXPECT_GE(both, from.size() / 2);
      EXPECT_GE(agree, 0.99 * both) << p.max_iterations << " iterations, " << p.epsilon << " px: " << agree << " of "
                                     << both << " within 0.001 px of OpenCV";
    }
  }
}

TEST(LkCore, PointsThatLeaveTheImageGetStatusZero) {
  cv::Mat img(240, 320, CV_8UC1);
  cv::randu(img, 0, 255);
  cv::GaussianBlur(img, img, cv::Size(5, 5), 1.5);
  const LkParams p = Params(15, 2, 30, 0.01);
  const std::vector<cv::Mat> a = Pyramid(img, p.window, p.max_level);
  const std::vector<cv::Point2f> from = {{5, 5}, {160, 120}, {310, 230}, {160, 120}, {-40, 100}, {160, 120}};
  const float nan = std::numeric_limits<float>::quiet_NaN();
  // Starts far outside, at NaN, at a huge value, and one point that starts outside the image.
  const std::vector<cv::Point2f> guess = {{-60, 5}, {160, 400}, {400, 230}, {nan, 120}, {-40, 100}, {1e30f, 1e30f}};
  const LkRun own = Own(a, a, from, guess, p);
  for (size_t i = 0; i < from.size(); ++i) EXPECT_EQ(own.status[i], 0) << "point " << i;
  // The same points started in place track (the image against itself).
  const LkRun in_place = Own(a, a, {from[0], from[1], from[2]}, {from[0], from[1], from[2]}, p);
  for (size_t i = 0; i < 3; ++i) EXPECT_EQ(in_place.status[i], 1) << "point " << i;
}

TEST(LkCore, TexturelessAndOneDimensionalPatchesFailTheEigenvalueTestAsInOpenCv) {
  // Left: flat grey; middle: vertical stripes (strong gradient, one direction: aperture problem);
  // right: noise of contrast c added to grey, from below to above the 1e-4 threshold.
  const LkParams p = Params(15, 0, 30, 0.01);
  for (double c : {0.0, 0.3, 0.6, 1.0, 2.0, 4.0}) {
    cv::Mat img(120, 360, CV_8UC1, cv::Scalar(128));
    for (int x = 120; x < 240; ++x)
      if ((x / 4) % 2) img.col(x).setTo(200);
    cv::Mat noise(120, 120, CV_32F);
    cv::randn(noise, 0.0, c);
    cv::Mat right;
    noise.convertTo(right, CV_8U, 1.0, 128.0);
    right.copyTo(img(cv::Rect(240, 0, 120, 120)));
    const std::vector<cv::Mat> a = Pyramid(img, p.window, 0);
    const std::vector<cv::Point2f> from = {{60, 60}, {180.3f, 60}, {300, 60}};
    const LkRun own = Own(a, a, from, from, p), ref = OpenCv(a, a, from, from, p);
    SCOPED_TRACE(::testing::Message() << "contrast " << c);
    EXPECT_EQ(own.status[0], 0) << "flat";
    EXPECT_EQ(own.status[1], 0) << "stripes";
    EXPECT_EQ(own.status[2], ref.status[2]) << "noise";
    if (c == 0.0) {
      EXPECT_EQ(own.status[2], 0);
    }
    if (c == 4.0) {
      EXPECT_EQ(own.status[2], 1);
    }
  }
}

// Windows of one, two and three chunks (33: more rows than the kernels sum in int32 at once),
// points up to the image's edges (the AVX2 kernels' reads checked against the allocation).
TEST(LkCore, Avx2AndPortableKernelsGiveTheSameBits) {
  if (!LkAvx2Available()) GTEST_SKIP() << "this CPU has no AVX2: only the portable kernels run";
  cv::Mat img(200, 280, CV_8UC1);
  cv::randu(img, 0, 256);
  cv::GaussianBlur(img, img, cv::Size(3, 3), 0.8);
  // Hard edges too: the largest derivatives and mismatches the fixed-point sums must hold.
  for (int x = 0; x < 60; ++x) img.col(x).setTo((x / 2) % 2 ? 255 : 0);
  const cv::Matx23d M(1, 0, 1.7, 0, 1, -2.2);
  const cv::Mat moved = Warp(img, M);
  std::vector<cv::Point2f> from;
  for (float y = 0.25f; y < img.rows; y += 6.5f)
    for (float x = 0.5f; x < img.cols; x += 7.25f) from.emplace_back(x, y);
  from.emplace_back(img.cols - 1.f, img.rows - 1.f);
  for (int win : {9, 15, 21, 33}) {
    const LkParams p = Params(win, 2, 30, 0.01);
    const std::vector<cv::Mat> a = Pyramid(img, win, 2), b = Pyramid(moved, win, 2);
    const LkRun fast = Own(a, b, from, from, p, LkKernels::kAvx2), portable = Own(a, b, from, from, p, LkKernels::kPortable);
    size_t tracked = 0;
    for (size_t i = 0; i < from.size(); ++i) {
      ASSERT_EQ(fast.status[i], portable.status[i]) << "window " << win << ", point " << i;
      ASSERT_EQ(fast.pts[i].x, portable.pts[i].x) << "window " << win << ", point " << i;
      ASSERT_EQ(fast.pts[i].y, portable.pts[i].y) << "window " << win << ", point " << i;
      tracked += fast.status[i];
    }
    EXPECT_GT(tracked, from.size() / 2) << "window " << win;
  }
}

// The largest values the fixed point can hold in every pixel at once (intensity 255 against 0,
// derivatives +-4080 = 16 x 255): the sums are exact, in the AVX2 kernels too (int32 lanes
// added into int64 before they can overflow), for windows of 65 rows.
TEST(LkCore, KernelsSumTheLargestFixedPointValuesExactly) {
  for (int win : {15, 65}) {
    SCOPED_TRACE(::testing::Message() << "window " << win);
    const int stride = lk::kLanes * ((win + lk::kLanes - 1) / lk::kLanes);
    const int cols = stride + 2, rows = win + 1;  // what the kernels may read
    std::vector<uint8_t> bright(static_cast<size_t>(rows) * cols, 255);
    std::vector<int16_t> deriv(2 * static_cast<size_t>(rows) * cols);
    for (size_t k = 0; k < deriv.size(); ++k) deriv[k] = k % 2 ? -4080 : 4080;
    std::vector<int16_t> buf(3 * static_cast<size_t>(win) * stride);
    lk::Window t;
    t.win = win;
    t.stride = stride;
    t.I = buf.data();
    t.Ix = t.I + static_cast<size_t>(win) * stride;
    t.Iy = t.Ix + static_cast<size_t>(win) * stride;
    const lk::Weights w{4096, 4096, 4096, 4096};
    const int64_t n = static_cast<int64_t>(win) * win, d2 = 4080 * 4080;
    std::vector<lk::ExtractFn> extract = {lk::ExtractPortable};
    std::vector<lk::MismatchFn> mismatch = {lk::MismatchPortable};
#if DKVINS_LK_AVX2
    if (LkAvx2Available()) {
      extract.push_back(lk::ExtractAvx2);
      mismatch.push_back(lk::MismatchAvx2);
    }
#endif
    for (size_t k = 0; k < extract.size(); ++k) {
      const lk::GradientSums g = extract[k](bright.data(), cols, deriv.data(), 2 * cols, w, &t);
      EXPECT_EQ(g.xx, n * d2) << "kernel " << k;
      EXPECT_EQ(g.xy, -n * d2) << "kernel " << k;
      EXPECT_EQ(g.yy, n * d2) << "kernel " << k;
      // Against an image of zeros: J - I = -8160 (255 x 32) everywhere.
      const std::vector<uint8_t> dark(bright.size(), 0);
      const lk::MismatchSums m = mismatch[k](dark.data(), cols, w, t);
      EXPECT_EQ(m.x, -n * 8160 * 4080) << "kernel " << k;
      EXPECT_EQ(m.y, n * 8160 * 4080) << "kernel " << k;
    }
  }
}

TEST(LkCore, PyramidWithoutDerivativesGivesTheSameResults) {
  cv::Mat img(160, 200, CV_8UC1);
  cv::randu(img, 0, 256);
  cv::GaussianBlur(img, img, cv::Size(5, 5), 1.2);
  const cv::Mat moved = Warp(img, cv::Matx23d(1, 0, 3.4, 0, 1, 1.1));
  const LkParams p = Params(15, 2, 30, 0.01);
  std::vector<cv::Point2f> from;
  for (float y = 20; y < 140; y += 13) from.emplace_back(30.5f, y), from.emplace_back(100.25f, y + 0.5f);
  const std::vector<cv::Mat> b = Pyramid(moved, 15, 2, false);
  const LkRun with = Own(Pyramid(img, 15, 2, true), b, from, from, p), without = Own(Pyramid(img, 15, 2, false), b, from, from, p);
  for (size_t i = 0; i < from.size(); ++i) {
    EXPECT_EQ(with.status[i], without.status[i]) << i;
    EXPECT_EQ(with.pts[i], without.pts[i]) << i;
  }
}

TEST(LkCore, BadInputIsAClearError) {
  const cv::Mat img(64, 64, CV_8UC1, cv::Scalar(0));
  const std::vector<cv::Mat> a = Pyramid(img, 15, 1);
  std::vector<cv::Point2f> from = {{30, 30}}, to = from, none;
  const LkParams p = Params(15, 1, 10, 0.03);
  EXPECT_THROW(TrackLkPyramid({}, a, from, &to, p), std::invalid_argument);
  EXPECT_THROW(TrackLkPyramid({cv::Mat(64, 64, CV_32F)}, a, from, &to, p), std::invalid_argument);
  EXPECT_THROW(TrackLkPyramid(a, Pyramid(cv::Mat(32, 64, CV_8UC1), 15, 1), from, &to, p), std::invalid_argument);
  EXPECT_THROW(TrackLkPyramid(a, a, from, &none, p), std::invalid_argument);
  EXPECT_THROW(TrackLkPyramid(a, a, from, &to, Params(14, 1, 10, 0.03)), std::invalid_argument);
  FrontendOptions o;
  o.lk_implementation = "fast";
  EXPECT_NE(o.Check().find("lk_implementation"), std::string::npos);
}

}  // namespace
}  // namespace dkvins::frontend
