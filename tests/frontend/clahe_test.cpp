// dkvins::Clahe against cv::CLAHE: within one grey level everywhere, and different in under 1 % of
// the pixels. Exact agreement is not expected: cv::CLAHE's float weights (x / 94 - 0.5 is not exact
// in binary) land either side of the many exact half-way blends that integer weights round up.
#include "frontend/clahe.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "support/test_paths.h"

namespace dkvins::frontend {
namespace {

constexpr double kMaxFractionDiffering = 0.01;

struct Difference {
  double max_abs = 0.0;
  double fraction_differing = 0.0;
};

Difference CompareWithOpenCv(const cv::Mat& img, double clip, int tiles) {
  cv::Mat expected;
  cv::createCLAHE(clip, cv::Size(tiles, tiles))->apply(img, expected);
  const cv::Mat ours = Clahe(clip, tiles, tiles).Apply(img);
  EXPECT_EQ(ours.size(), img.size());
  EXPECT_EQ(ours.type(), CV_8UC1);
  cv::Mat diff;
  cv::absdiff(ours, expected, diff);
  Difference d;
  cv::minMaxLoc(diff, nullptr, &d.max_abs);
  d.fraction_differing = static_cast<double>(cv::countNonZero(diff)) / static_cast<double>(img.total());
  return d;
}

cv::Mat DarkNoisyScene(int cols, int rows, uint32_t seed) {
  // Dim gradient, blobs and sensor noise: the low-contrast images CLAHE is for.
  cv::Mat img(rows, cols, CV_8UC1);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 3.0);
  for (int y = 0; y < rows; ++y)
    for (int x = 0; x < cols; ++x) {
      const double v = 20.0 + 25.0 * x / cols + 15.0 * std::sin(0.05 * x) * std::cos(0.07 * y) + noise(rng);
      img.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(v);
    }
  cv::circle(img, cv::Point(cols / 3, rows / 2), rows / 6, cv::Scalar(120), cv::FILLED);
  return img;
}

TEST(Clahe, MatchesOpenCvWithinOneGreyLevelOnADarkScene) {
  const cv::Mat img = DarkNoisyScene(752, 480, 1);
  for (const double clip : {0.0, 1.0, 3.0, 40.0})
    for (const int tiles : {1, 4, 8}) {
      const Difference d = CompareWithOpenCv(img, clip, tiles);
      EXPECT_LE(d.max_abs, 1.0) << "clip " << clip << " tiles " << tiles;
      EXPECT_LT(d.fraction_differing, kMaxFractionDiffering) << "clip " << clip << " tiles " << tiles;
    }
}

TEST(Clahe, MatchesOpenCvOnUniformNoise) {
  cv::Mat img(480, 640, CV_8UC1);
  cv::randu(img, 0, 256);
  const Difference d = CompareWithOpenCv(img, 3.0, 8);
  EXPECT_LE(d.max_abs, 1.0);
  EXPECT_LT(d.fraction_differing, kMaxFractionDiffering);
}

TEST(Clahe, MatchesOpenCvWhereTheTilesDoNotDivideTheImage) {
  // cv::CLAHE then takes its histograms from a reflect-101 extension of the image.
  for (const cv::Size size : {cv::Size(641, 479), cv::Size(512, 509), cv::Size(517, 512)}) {
    const Difference d = CompareWithOpenCv(DarkNoisyScene(size.width, size.height, 2), 3.0, 8);
    EXPECT_LE(d.max_abs, 1.0) << size;
    EXPECT_LT(d.fraction_differing, kMaxFractionDiffering) << size;
  }
  // Tiles of 5x3 pixels: half-way blends everywhere, so only the one-level bound holds.
  EXPECT_LE(CompareWithOpenCv(DarkNoisyScene(37, 23, 3), 3.0, 8).max_abs, 1.0);
}

TEST(Clahe, MatchesOpenCvOnARealEurocImage) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro");
  const auto dir = test::SharedDir() / "data/euroc_v101_micro/mav0/cam0/data";
  const cv::Mat img = cv::imread((dir / "1403715273262142976.png").string(), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(img.empty());
  const Difference d = CompareWithOpenCv(img, 3.0, 8);
  EXPECT_LE(d.max_abs, 1.0);
  EXPECT_LT(d.fraction_differing, kMaxFractionDiffering);
}

TEST(Clahe, RefusesWrongImagesAndTiles) {
  EXPECT_THROW(Clahe(3.0, 0, 8), ConfigError);
  const Clahe clahe(3.0, 8, 8);
  EXPECT_THROW(clahe.Apply(cv::Mat(480, 752, CV_8UC3, cv::Scalar(0))), DataError);
  EXPECT_THROW(clahe.Apply(cv::Mat(480, 752, CV_16UC1, cv::Scalar(0))), DataError);
  EXPECT_THROW(clahe.Apply(cv::Mat(4, 4, CV_8UC1, cv::Scalar(0))), DataError);
}

// The SIMD blend (SSE2 builds) against the portable one, bit for bit: noise that fills every
// grey level, a dark scene, bright and black images (the largest and smallest blends), sizes
// whose spans leave SIMD tails, and tiles near the 16-bit limits (125 x 125 px: the largest
// products; 128 x 128 falls back to the scalar blend).
TEST(Clahe, SimdBlendEqualsTheScalarBlendBitForBit) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> grey(0, 255);
  const auto noise = [&](int cols, int rows) {
    cv::Mat img(rows, cols, CV_8UC1);
    for (int y = 0; y < rows; ++y)
      for (int x = 0; x < cols; ++x) img.at<uint8_t>(y, x) = static_cast<uint8_t>(grey(rng));
    return img;
  };
  struct Case {
    cv::Mat img;
    int tiles;
  };
  const std::vector<Case> cases = {{noise(752, 480), 8},
                                   {DarkNoisyScene(752, 480, 3), 8},
                                   {cv::Mat(480, 752, CV_8UC1, cv::Scalar(255)), 8},
                                   {cv::Mat(480, 752, CV_8UC1, cv::Scalar(0)), 8},
                                   {noise(512, 512), 8},
                                   {noise(37, 23), 4},
                                   {noise(250, 250), 2},
                                   {noise(256, 256), 2},
                                   {DarkNoisyScene(1280, 1024, 4), 8}};
  for (const Case& c : cases)
    for (const double clip : {0.0, 2.0, 40.0}) {
      const Clahe clahe(clip, c.tiles, c.tiles);
      const cv::Mat simd = clahe.Apply(c.img), scalar = clahe.ApplyScalar(c.img);
      ASSERT_EQ(simd.size(), scalar.size());
      EXPECT_EQ(cv::countNonZero(simd != scalar), 0) << c.img.cols << "x" << c.img.rows << " tiles " << c.tiles
                                                      << " clip " << clip;
    }
}

// Every numerator of the domain (below 2^24 and below 2^15 d; a blend gives below 256 d) for
// EuRoC's divisor (4 x 94 x 60, where the float estimate alone is one too small 34 times), the
// 16-bit extremes and odd divisors.
TEST(SimdFloorDivide, EqualsIntegerDivisionForEveryNumerator) {
  std::vector<int32_t> m(1 << 24), q(m.size());
  for (size_t i = 0; i < m.size(); ++i) m[i] = static_cast<int32_t>(i);
  for (const int d : {4 * 94 * 60, 4 * 47 * 30, 4 * 125 * 125, 65535, 1, 3, 7919}) {
    const size_t n = std::min<size_t>(m.size(), (size_t{1} << 15) * static_cast<size_t>(d));
    if (!SimdFloorDivide(m.data(), n, d, q.data())) GTEST_SKIP() << "built without SSE2";
    size_t wrong = 0, first = 0;
    for (size_t i = 0; i < n; ++i)
      if (q[i] != m[i] / d && wrong++ == 0) first = i;
    EXPECT_EQ(wrong, 0u) << "d " << d << ", first at m = " << first << ": " << q[first];
  }
}

TEST(RoundingDivider, RoundsEveryBlendValueLikeIntegerDivision) {
  // Every numerator a blend can produce (0 .. 255 d) for the divisors of EuRoC, TUM-VI and small tiles.
  for (const uint64_t d : {4u * 94 * 60, 4u * 64 * 64, 4u * 1 * 1, 4u * 3 * 7, (1u << 20) - 1}) {
    const RoundingDivider divide(d);
    ASSERT_TRUE(divide.Exact()) << d;
    const uint64_t step = d > 100000 ? 7 : 1;
    for (uint64_t n = 0; n <= 255ull * d; n += step) ASSERT_EQ(divide(n), (n + d / 2) / d) << "n " << n << " d " << d;
  }
  const RoundingDivider large(1u << 22);
  EXPECT_FALSE(large.Exact());
  EXPECT_EQ(large(255ull << 22), 255u);
  EXPECT_EQ(large((255ull << 22) + (1u << 21)), 256u);  // the half rounds up
}

}  // namespace
}  // namespace dkvins::frontend
