// OpenCV extractors (ORB, SIFT, AKAZE) and the keypoint spreading, on a synthetic texture.
#include "frontend/opencv_extractors.h"

#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "frontend/frontend_options.h"

namespace dkvins::frontend {
namespace {

// Smoothed random texture (plenty of corners at all scales), deterministic.
cv::Mat Texture(int w, int h, unsigned seed) {
  cv::Mat noise(h / 4, w / 4, CV_8U);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
  cv::Mat big;
  cv::resize(noise, big, cv::Size(w, h), 0, 0, cv::INTER_CUBIC);
  cv::GaussianBlur(big, big, cv::Size(0, 0), 1.0);
  return big;
}

TEST(SpreadKeypoints, TakesTheBestOfEveryCellFirst) {
  std::vector<cv::KeyPoint> kps;
  // 50 strong keypoints crowded in the top-left cell, one weak one in each other cell.
  for (int i = 0; i < 50; ++i) kps.emplace_back(cv::Point2f(1.0f + (i % 10) * 4.0f, 1.0f + (i / 10) * 4.0f), 1.f, -1, 100.0f + i);
  for (int cy = 0; cy < 4; ++cy)
    for (int cx = 0; cx < 4; ++cx)
      if (cx + cy > 0) kps.emplace_back(cv::Point2f(50.0f * cx + 25.0f, 50.0f * cy + 25.0f), 1.f, -1, 1.0f + cx + 4 * cy);
  const std::vector<int> pick = SpreadKeypoints(kps, cv::Size(200, 200), 20, 50);
  ASSERT_EQ(pick.size(), 20u);
  // Round one: the best of each of the 16 cells, by response: the crowded cell's best (149) first.
  EXPECT_EQ(pick[0], 49);
  std::vector<int> first(pick.begin(), pick.begin() + 16);
  for (int k = 50; k < 65; ++k) EXPECT_NE(std::find(first.begin(), first.end(), k), first.end()) << k;
  // Then the crowded cell's next best ones.
  EXPECT_EQ(pick[16], 48);
  EXPECT_EQ(pick[19], 45);
  // Budget larger than the keypoints: all of them, each once.
  std::vector<int> all = SpreadKeypoints(kps, cv::Size(200, 200), 1000, 50);
  std::sort(all.begin(), all.end());
  ASSERT_EQ(all.size(), kps.size());
  for (size_t i = 0; i < all.size(); ++i) EXPECT_EQ(all[i], static_cast<int>(i));
  // Separation: the crowded keypoints are 4 px apart; with 5 px only every other one survives.
  const std::vector<int> sep = SpreadKeypoints(kps, cv::Size(200, 200), 1000, 50, 5.0);
  for (size_t i = 0; i < sep.size(); ++i)
    for (size_t j = i + 1; j < sep.size(); ++j) EXPECT_GE(cv::norm(kps[sep[i]].pt - kps[sep[j]].pt), 5.0);
  EXPECT_LT(sep.size(), kps.size());
  EXPECT_GT(sep.size(), 15u + 12u);
}

struct Kind {
  const char* name;
  DescriptorType type;
  int cols;
  int depth;
};

TEST(OpenCvExtractor, DescriptorsBudgetMaskAndSpread) {
  const cv::Mat img = Texture(640, 480, 7);
  for (const Kind& k : {Kind{"orb", DescriptorType::kBinary, 32, CV_8U}, Kind{"sift", DescriptorType::kFloat, 128, CV_32F},
                        Kind{"akaze", DescriptorType::kBinary, 61, CV_8U}}) {
    SCOPED_TRACE(k.name);
    OpenCvExtractor ex(k.name, DescriptorOptions());
    EXPECT_EQ(ex.name(), k.name);
    EXPECT_EQ(ex.descriptor_type(), k.type);
    const ExtractedFeatures f = ex.Extract(img, 200);
    EXPECT_EQ(f.type, k.type);
    EXPECT_EQ(f.image_size, img.size());
    ASSERT_GE(f.size(), 150);
    ASSERT_LE(f.size(), 200);
    ASSERT_EQ(f.descriptors.rows, f.size());
    EXPECT_EQ(f.descriptors.cols, k.cols);
    EXPECT_EQ(f.descriptors.depth(), k.depth);
    if (k.type == DescriptorType::kFloat) {
      for (int r = 0; r < f.descriptors.rows; ++r) EXPECT_NEAR(cv::norm(f.descriptors.row(r)), 1.0, 1e-5);
    }
    // Spread: every quadrant holds at least 15% of the keypoints.
    int quad[4] = {0, 0, 0, 0};
    for (const auto& kp : f.keypoints) ++quad[(kp.pt.x >= 320) + 2 * (kp.pt.y >= 240)];
    for (int q : quad) EXPECT_GE(q, 0.15 * f.size());
    // Mask: nothing detected in the forbidden left half.
    cv::Mat mask(img.size(), CV_8U, cv::Scalar(255));
    mask(cv::Rect(0, 0, 320, 480)).setTo(0);
    const ExtractedFeatures m = ex.Extract(img, 200, mask);
    ASSERT_GT(m.size(), 50);
    for (const auto& kp : m.keypoints) EXPECT_GE(kp.pt.x, 319.5f);
    // Deterministic.
    const ExtractedFeatures again = ex.Extract(img, 200);
    ASSERT_EQ(again.size(), f.size());
    EXPECT_EQ(cv::norm(again.descriptors, f.descriptors, cv::NORM_INF), 0.0);
    // Bad input.
    EXPECT_THROW(ex.Extract(cv::Mat(), 10), DataError);
    EXPECT_THROW(ex.Extract(cv::Mat(480, 640, CV_8UC3, cv::Scalar(0)), 10), DataError);
    EXPECT_THROW(ex.Extract(img, 10, cv::Mat(10, 10, CV_8U, cv::Scalar(255))), DataError);
    EXPECT_EQ(ex.Extract(img, 0).size(), 0);
  }
}

TEST(OpenCvExtractor, OrbBudgetAndFactory) {
  const cv::Mat img = Texture(640, 480, 3);
  DescriptorOptions o;
  EXPECT_EQ(o.orb_features, 1500);
  EXPECT_EQ(o.orb_levels, 8);
  EXPECT_EQ(o.orb_fast_threshold, 20);
  EXPECT_EQ(o.orb_patch_size, 31);
  EXPECT_EQ(o.orb_wta_k, 2);
  EXPECT_EQ(o.ratio, 0.7);
  o.orb_features = 60;
  EXPECT_LE(OpenCvExtractor("orb", o).Extract(img, 1000).size(), 60);  // its own budget caps too
  EXPECT_THROW(OpenCvExtractor("surf", o), ConfigError);
  FrontendOptions fo;
  fo.tracker = "akaze";
  EXPECT_EQ(MakeFeatureExtractor(fo)->name(), "akaze");
  fo.tracker = "klt";
  EXPECT_THROW(MakeFeatureExtractor(fo), ConfigError);
}

}  // namespace
}  // namespace dkvins::frontend
