// GoodFeaturesInMask against cv::goodFeaturesToTrack: the same corners in the same order, on real
// EuRoC images and synthetic ones (ties, odd sizes, flat images), with the KLT tracker's kind of
// masks (circles around tracked features, a border) and others; MinEigenValWhere against
// cv::cornerMinEigenVal, bit for bit.
#include <algorithm>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "frontend/masked_corners.h"
#include "frontend/min_eigen_val.h"
#include "support/test_paths.h"

namespace dkvins::frontend {
namespace {

namespace fs = std::filesystem;

// The tracker's mask: free inside a border, minus discs of `radius` around up to `count` random
// points at least `radius` apart (as tracked features are).
cv::Mat TrackerMask(cv::Size size, int count, int radius, int border, unsigned seed) {
  cv::Mat mask(size, CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(border, border, size.width - 2 * border, size.height - 2 * border)).setTo(255);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> ux(0.0f, size.width - 1.0f), uy(0.0f, size.height - 1.0f);
  std::vector<cv::Point2f> points;
  for (int tries = 0; tries < 100 * count && static_cast<int>(points.size()) < count; ++tries) {
    const cv::Point2f p(ux(rng), uy(rng));
    bool apart = true;
    for (const cv::Point2f& q : points) apart = apart && cv::norm(p - q) >= radius;
    if (!apart) continue;
    points.push_back(p);
    cv::circle(mask, cv::Point(cvRound(p.x), cvRound(p.y)), radius, cv::Scalar(0), cv::FILLED);
  }
  return mask;
}

// Compares both detectors; returns the share of the image GoodFeaturesInMask scored.
double ExpectSameCorners(const cv::Mat& img, const cv::Mat& mask, int max_corners, double quality, double min_dist,
                         const std::string& what) {
  std::vector<cv::Point2f> expected;
  cv::goodFeaturesToTrack(img, expected, max_corners, quality, min_dist, mask);
  double scored = -1.0;
  const std::vector<cv::Point2f> got = GoodFeaturesInMask(img, mask, max_corners, quality, min_dist, &scored);
  EXPECT_EQ(got.size(), expected.size()) << what;
  const size_t n = std::min(got.size(), expected.size());
  size_t first_diff = n;
  for (size_t i = 0; i < n && first_diff == n; ++i)
    if (got[i] != expected[i]) first_diff = i;
  EXPECT_EQ(first_diff, n) << what << ": corner " << first_diff << " differs"
                           << (first_diff < n ? ": got (" + std::to_string(got[first_diff].x) + ", " +
                                                    std::to_string(got[first_diff].y) + "), OpenCV (" +
                                                    std::to_string(expected[first_diff].x) + ", " +
                                                    std::to_string(expected[first_diff].y) + ")"
                                              : std::string());
  return scored;
}

std::vector<cv::Mat> EurocImages(size_t count) {
  const fs::path dir = test::SharedDir() / "data/euroc_v101_micro/mav0/cam0/data";
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".png") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  std::vector<cv::Mat> out;
  for (size_t i = 0; i < files.size() && out.size() < count; i += 9)
    out.push_back(cv::imread(files[i].string(), cv::IMREAD_GRAYSCALE));
  return out;
}

TEST(GoodFeaturesInMask, EqualsGoodFeaturesToTrackOnEurocImagesWithTrackerMasks) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro");
  const std::vector<cv::Mat> images = EurocImages(10);
  ASSERT_EQ(images.size(), 10u);
  int partial = 0;
  for (size_t i = 0; i < images.size(); ++i) {
    const cv::Mat& img = images[i];
    ASSERT_EQ(img.type(), CV_8UC1);
    const std::string tag = "image " + std::to_string(i);
    // As KltTracker: 150 features, 30 px apart, border 2; masks of 100-145 tracked features.
    for (int tracked : {100, 130, 145}) {
      const cv::Mat mask = TrackerMask(img.size(), tracked, 30, 2, static_cast<unsigned>(i * 7 + tracked));
      const double scored = ExpectSameCorners(img, mask, 150 - tracked, 0.01, 30.0, tag + " tracked " +
                                                                                        std::to_string(tracked));
      if (scored < 0.5) ++partial;
    }
    ExpectSameCorners(img, TrackerMask(img.size(), 0, 0, 2, 1), 150, 0.01, 30.0, tag + " border only");
    ExpectSameCorners(img, cv::Mat(), 300, 0.001, 10.0, tag + " no mask");
    ExpectSameCorners(img, TrackerMask(img.size(), 300, 12, 5, 3), 0, 0.05, 0.0, tag + " no limit, no spacing");
  }
  EXPECT_GT(partial, 15) << "the masks left most of the image free: the masked scoring was hardly exercised";
}

// Bitwise equality of two float images at the pixels where need is set.
void ExpectSameScores(const cv::Mat& img, const cv::Mat& need, const std::string& what) {
  cv::Mat expected;
  cv::cornerMinEigenVal(img, expected, 3, 3);
  const cv::Mat got = MinEigenValWhere(img, need);
  int differ = 0, checked = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      if (!need.at<uchar>(y, x)) continue;
      ++checked;
      const float a = got.at<float>(y, x), b = expected.at<float>(y, x);
      if (std::memcmp(&a, &b, sizeof(float)) != 0 && ++differ <= 3)
        ADD_FAILURE() << what << ": score at (" << x << ", " << y << ") " << a << " != OpenCV's " << b;
    }
  EXPECT_EQ(differ, 0) << what << ": " << differ << " of " << checked << " scores differ";
}

// Uniform 8-bit noise, drawn row by row from rng.
cv::Mat NoiseImage(cv::Size size, std::mt19937* rng) {
  std::uniform_int_distribution<int> u8(0, 255);
  cv::Mat noise(size, CV_8UC1);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) noise.at<uchar>(y, x) = static_cast<uchar>(u8(*rng));
  return noise;
}

TEST(MinEigenValWhere, EqualsCornerMinEigenValBitForBit) {
  std::vector<cv::Mat> images;
  if (!test::SharedDir().empty() && fs::exists(test::SharedDir() / "data/euroc_v101_micro"))
    images = EurocImages(10);
  else
    std::cout << "shared data 'data/euroc_v101_micro' not found: synthetic images only\n";
  std::mt19937 rng(3);
  for (cv::Size size : {cv::Size(752, 480), cv::Size(203, 117), cv::Size(3, 3), cv::Size(9, 41)}) {
    const cv::Mat noise = NoiseImage(size, &rng);
    cv::Mat smooth;
    cv::GaussianBlur(noise, smooth, cv::Size(0, 0), 1.5);
    images.push_back(noise);
    images.push_back(smooth);
  }
  for (size_t i = 0; i < images.size(); ++i) {
    const cv::Mat& img = images[i];
    const std::string tag = "image " + std::to_string(i) + " (" + std::to_string(img.cols) + "x" +
                            std::to_string(img.rows) + ")";
    ExpectSameScores(img, cv::Mat(img.size(), CV_8UC1, cv::Scalar(1)), tag + ", everywhere");
    ExpectSameScores(img, TrackerMask(img.size(), 120, 30, 0, static_cast<unsigned>(i)), tag + ", masked");
  }
}

TEST(GoodFeaturesInMask, EqualsGoodFeaturesToTrackOnSyntheticImages) {
  std::mt19937 rng(11);
  for (cv::Size size : {cv::Size(752, 480), cv::Size(203, 117), cv::Size(64, 64), cv::Size(37, 301)}) {
    const cv::Mat noise = NoiseImage(size, &rng);
    cv::Mat smooth;
    cv::GaussianBlur(noise, smooth, cv::Size(0, 0), 2.0);
    const std::string tag = std::to_string(size.width) + "x" + std::to_string(size.height);
    for (int tracked : {0, 5, 40}) {
      const cv::Mat mask = TrackerMask(size, tracked, std::max(4, size.width / 12), 2, 5u + tracked);
      ExpectSameCorners(smooth, mask, 100, 0.01, 8.0, tag + " smooth, tracked " + std::to_string(tracked));
      ExpectSameCorners(noise, mask, 0, 0.2, 3.0, tag + " noise, tracked " + std::to_string(tracked));
      // Quality 1: OpenCV keeps scores above the best one only, i.e. none.
      ExpectSameCorners(smooth, mask, 0, 1.0, 0.0, tag + " quality 1, tracked " + std::to_string(tracked));
    }
  }
}

TEST(GoodFeaturesInMask, BreaksTiesAsOpenCvOnRepeatedCorners) {
  // A checkerboard: every inner corner has the same score, so the order is all tie-breaking.
  cv::Mat board(480, 752, CV_8UC1);
  for (int y = 0; y < board.rows; ++y)
    for (int x = 0; x < board.cols; ++x) board.at<uchar>(y, x) = ((x / 16 + y / 16) % 2) ? 200 : 40;
  for (int tracked : {0, 60, 120}) {
    const cv::Mat mask = TrackerMask(board.size(), tracked, 30, 2, 9u + tracked);
    ExpectSameCorners(board, mask, 40, 0.01, 30.0, "board, tracked " + std::to_string(tracked));
    ExpectSameCorners(board, mask, 0, 0.01, 0.0, "board, all, tracked " + std::to_string(tracked));
  }
}

TEST(GoodFeaturesInMask, FindsNothingWhereNothingIsFreeOrFlat) {
  const cv::Mat flat(120, 160, CV_8UC1, cv::Scalar(90));
  ExpectSameCorners(flat, cv::Mat(), 50, 0.01, 10.0, "flat");
  EXPECT_TRUE(GoodFeaturesInMask(flat, cv::Mat(), 50, 0.01, 10.0).empty());
  cv::Mat board(120, 160, CV_8UC1);
  for (int y = 0; y < board.rows; ++y)
    for (int x = 0; x < board.cols; ++x) board.at<uchar>(y, x) = ((x / 10 + y / 10) % 2) ? 255 : 0;
  const cv::Mat closed(board.size(), CV_8UC1, cv::Scalar(0));
  ExpectSameCorners(board, closed, 50, 0.01, 10.0, "mask closed");
  EXPECT_TRUE(GoodFeaturesInMask(board, closed, 50, 0.01, 10.0).empty());
}

}  // namespace
}  // namespace dkvins::frontend
