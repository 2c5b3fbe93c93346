// NnMatcher: mutual and ratio logic on constructed descriptors, the allowed mask, and agreement
// with a brute-force reference on random unit descriptors.
#include "frontend/nn_matcher.h"

#include <random>

#include <gtest/gtest.h>

#include "core/error.h"

namespace dkvins::frontend {
namespace {

ExtractedFeatures Features(const std::vector<std::vector<float>>& rows) {
  ExtractedFeatures f;
  f.type = DescriptorType::kFloat;
  f.descriptors = cv::Mat(static_cast<int>(rows.size()), static_cast<int>(rows.empty() ? 1 : rows[0].size()), CV_32F);
  for (int i = 0; i < f.descriptors.rows; ++i) {
    for (int j = 0; j < f.descriptors.cols; ++j) f.descriptors.at<float>(i, j) = rows[i][j];
    f.descriptors.row(i) /= cv::norm(f.descriptors.row(i));
    f.keypoints.emplace_back(cv::Point2f(float(i), 0.f), 8.f);
  }
  return f;
}

ExtractedFeatures RandomUnit(int n, int d, std::mt19937& rng) {
  std::normal_distribution<float> g;
  std::vector<std::vector<float>> rows(n, std::vector<float>(d));
  for (auto& r : rows)
    for (auto& v : r) v = g(rng);
  return Features(rows);
}

TEST(NnMatcher, MutualOnly) {
  // a0 and a1 both prefer b0; b0 prefers a0 -> only (0, 0). a2 <-> b1 mutual.
  const auto a = Features({{1, 0, 0}, {0.9f, 0.3f, 0}, {0, 0, 1}});
  const auto b = Features({{1, 0.05f, 0}, {0, 0.1f, 1}});
  NnMatcher m({});
  const auto matches = m.Match(a, b);
  ASSERT_EQ(matches.size(), 2u);
  EXPECT_EQ(matches[0].queryIdx, 0);
  EXPECT_EQ(matches[0].trainIdx, 0);
  EXPECT_EQ(matches[1].queryIdx, 2);
  EXPECT_EQ(matches[1].trainIdx, 1);
  EXPECT_NEAR(matches[0].distance, cv::norm(a.descriptors.row(0) - b.descriptors.row(0)), 1e-5);
}

TEST(NnMatcher, MaxDistanceAndRatio) {
  const auto a = Features({{1, 0}});
  const auto b = Features({{1, 0.3f}, {1, -0.35f}});  // two similar candidates: ambiguous
  NnMatcherOptions o;
  EXPECT_EQ(NnMatcher(o).Match(a, b).size(), 1u);
  o.ratio = 0.8;
  EXPECT_TRUE(NnMatcher(o).Match(a, b).empty());
  o.ratio = 1.0;
  o.max_distance = 0.2;  // |a - b0| = 0.29
  EXPECT_TRUE(NnMatcher(o).Match(a, b).empty());
  o.max_distance = 0.3;
  EXPECT_EQ(NnMatcher(o).Match(a, b).size(), 1u);
  EXPECT_THROW(NnMatcher(NnMatcherOptions{0.0, 1.0}), ConfigError);
  EXPECT_THROW(NnMatcher(NnMatcherOptions{1.0, 1.5}), ConfigError);
}

TEST(NnMatcher, AllowedMaskRespected) {
  const auto a = Features({{1, 0}, {0, 1}});
  const auto b = Features({{1, 0.01f}, {0.01f, 1}, {0.7f, 0.7f}});
  cv::Mat allowed(2, 3, CV_8U, cv::Scalar(1));
  allowed.at<uint8_t>(0, 0) = 0;  // a0 may not take b0: its best allowed is b2
  const auto matches = NnMatcher({}).Match(a, b, allowed);
  for (const auto& mt : matches) EXPECT_NE(allowed.at<uint8_t>(mt.queryIdx, mt.trainIdx), 0);
  ASSERT_EQ(matches.size(), 2u);
  EXPECT_EQ(matches[0].trainIdx, 2);
  EXPECT_EQ(matches[1].trainIdx, 1);
  EXPECT_THROW(NnMatcher({}).Match(a, b, cv::Mat(3, 2, CV_8U, cv::Scalar(1))), DataError);
}

TEST(NnMatcher, AgreesWithBruteForceOnRandomData) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 3; ++trial) {
    const auto a = RandomUnit(300, 64, rng), b = RandomUnit(257, 64, rng);
    cv::Mat allowed(a.size(), b.size(), CV_8U);
    cv::randu(allowed, 0, 2);
    if (trial == 0) allowed = cv::Mat();
    NnMatcherOptions o{1.3, trial == 2 ? 0.95 : 1.0};
    const auto got = NnMatcher(o).Match(a, b, allowed);
    // Reference: double-precision distances, O(n m) loops.
    auto dist = [&](int i, int j) {
      if (!allowed.empty() && !allowed.at<uint8_t>(i, j)) return 1e9;
      return cv::norm(a.descriptors.row(i), b.descriptors.row(j), cv::NORM_L2);
    };
    std::vector<cv::DMatch> want;
    for (int i = 0; i < a.size(); ++i) {
      int j1 = -1;
      double d1 = 1e9, d2 = 1e9;
      for (int j = 0; j < b.size(); ++j) {
        const double d = dist(i, j);
        if (d < d1) { d2 = d1; d1 = d; j1 = j; } else if (d < d2) { d2 = d; }
      }
      if (j1 < 0 || d1 >= 1e9) continue;
      int i1 = -1;
      double e1 = 1e9;
      for (int k = 0; k < a.size(); ++k)
        if (dist(k, j1) < e1) { e1 = dist(k, j1); i1 = k; }
      if (i1 != i || d1 > o.max_distance) continue;
      if (o.ratio < 1 && d2 < 1e9 && !(d1 < o.ratio * d2)) continue;
      want.emplace_back(i, j1, static_cast<float>(d1));
    }
    ASSERT_EQ(got.size(), want.size()) << "trial " << trial;
    EXPECT_GT(want.size(), 5u);
    for (size_t k = 0; k < want.size(); ++k) {
      EXPECT_EQ(got[k].queryIdx, want[k].queryIdx);
      EXPECT_EQ(got[k].trainIdx, want[k].trainIdx);
      EXPECT_NEAR(got[k].distance, want[k].distance, 1e-4);
    }
  }
}

TEST(NnMatcher, EmptyAndBadInput) {
  const auto a = Features({{1, 0}});
  ExtractedFeatures empty;
  EXPECT_TRUE(NnMatcher({}).Match(a, empty).empty());
  auto bin = a;
  bin.type = DescriptorType::kBinary;
  EXPECT_THROW(NnMatcher({}).Match(bin, a), DataError);
  EXPECT_THROW(NnMatcher({}).Match(a, Features({{1, 0, 0}})), DataError);
}

}  // namespace
}  // namespace dkvins::frontend
