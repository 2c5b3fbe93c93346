// BruteForceMatcher on constructed descriptors: distances, Lowe ratio test, cross-check,
// one use per train index, the allowed mask, and bad input.
#include "frontend/bf_matcher.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace dkvins::frontend {
namespace {

// Binary features whose rows are given as 32-byte patterns: row r has its first bits[r] bits set.
ExtractedFeatures Binary(const std::vector<int>& bits) {
  ExtractedFeatures f;
  f.type = DescriptorType::kBinary;
  f.descriptors = cv::Mat::zeros(static_cast<int>(bits.size()), 32, CV_8U);
  for (size_t r = 0; r < bits.size(); ++r) {
    for (int b = 0; b < bits[r]; ++b) f.descriptors.at<uchar>(static_cast<int>(r), b / 8) |= static_cast<uchar>(1u << (b % 8));
    f.keypoints.emplace_back(cv::Point2f(10.0f * r, 0.0f), 1.0f);
  }
  return f;
}

ExtractedFeatures Float(const std::vector<std::vector<float>>& rows) {
  ExtractedFeatures f;
  f.type = DescriptorType::kFloat;
  f.descriptors = cv::Mat(static_cast<int>(rows.size()), static_cast<int>(rows[0].size()), CV_32F);
  for (size_t r = 0; r < rows.size(); ++r) {
    for (size_t c = 0; c < rows[r].size(); ++c) f.descriptors.at<float>(static_cast<int>(r), static_cast<int>(c)) = rows[r][c];
    f.keypoints.emplace_back(cv::Point2f(10.0f * r, 0.0f), 1.0f);
  }
  return f;
}

TEST(BruteForceMatcher, HammingDistancesAndRatioTest) {
  // Hamming distance between "first m bits" and "first n bits" is |m - n|.
  const ExtractedFeatures a = Binary({10, 100});
  const ExtractedFeatures b = Binary({12, 40, 90, 110});
  // a0: best b0 (2), second b1 (30): 2 < 0.7 * 30 passes.
  // a1: best b2 / b3 (10, 10): a tie fails any ratio < 1.
  BruteForceMatcher m(0.7, false);
  const auto matches = m.Match(a, b);
  ASSERT_EQ(matches.size(), 1u);
  EXPECT_EQ(matches[0].queryIdx, 0);
  EXPECT_EQ(matches[0].trainIdx, 0);
  EXPECT_FLOAT_EQ(matches[0].distance, 2.0f);
  // ratio 1 = nearest neighbour only: a1 gets the first of the tied pair.
  const auto nn = BruteForceMatcher(1.0, false).Match(a, b);
  ASSERT_EQ(nn.size(), 2u);
  EXPECT_EQ(nn[1].queryIdx, 1);
  EXPECT_EQ(nn[1].trainIdx, 2);
  EXPECT_FLOAT_EQ(nn[1].distance, 10.0f);
}

TEST(BruteForceMatcher, RatioBoundaryIsStrict) {
  // a0 -> b0 at 7, b1 at 10: 7 < 0.7 * 10 is false (equal), 7 < 0.71 * 10 true.
  const ExtractedFeatures a = Binary({50});
  const ExtractedFeatures b = Binary({57, 40});
  EXPECT_TRUE(BruteForceMatcher(0.7, false).Match(a, b).empty());
  EXPECT_EQ(BruteForceMatcher(0.71, false).Match(a, b).size(), 1u);
}

TEST(BruteForceMatcher, AllowedMaskRestrictsBothNeighbours) {
  const ExtractedFeatures a = Binary({100});
  const ExtractedFeatures b = Binary({90, 110, 200});
  BruteForceMatcher m(0.7, false);
  EXPECT_TRUE(m.Match(a, b).empty());  // tie 10 / 10
  cv::Mat allowed = (cv::Mat_<uchar>(1, 3) << 0, 1, 1);
  // Only b1 (10) and b2 (100) remain: 10 < 70 passes.
  auto r = m.Match(a, b, allowed);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].trainIdx, 1);
  // A single allowed candidate passes the ratio test.
  allowed = (cv::Mat_<uchar>(1, 3) << 0, 0, 1);
  r = m.Match(a, b, allowed);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].trainIdx, 2);
  // Nothing allowed: no match.
  allowed = cv::Mat::zeros(1, 3, CV_8U);
  EXPECT_TRUE(m.Match(a, b, allowed).empty());
}

TEST(BruteForceMatcher, EachTrainUsedOnceAndCrossCheck) {
  // a0 (21) and a1 (24) both have b0 (22) nearest (1 and 2, vs 79 and 76 to b1); a2 (95) -> b1.
  const ExtractedFeatures a = Binary({21, 24, 95});
  const ExtractedFeatures b = Binary({22, 100});
  // Without cross-check: a0 (1) beats a1 (2) for b0.
  auto r = BruteForceMatcher(0.7, false).Match(a, b);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].queryIdx, 0);
  EXPECT_EQ(r[0].trainIdx, 0);
  EXPECT_EQ(r[1].queryIdx, 2);
  EXPECT_EQ(r[1].trainIdx, 1);
  // Cross-check keeps the mutual pairs only: b0's nearest is a0, b1's nearest is a2.
  r = BruteForceMatcher(1.0, true).Match(a, b);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].queryIdx, 0);
  EXPECT_EQ(r[1].queryIdx, 2);
  // A query whose nearest prefers another query fails the cross-check even when the ratio
  // test passes: a = {30}, {24}; b = {22}: b0's nearest is a1.
  r = BruteForceMatcher(1.0, true).Match(Binary({30, 24}), Binary({22}));
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].queryIdx, 1);
}

TEST(BruteForceMatcher, L2ForFloatDescriptors) {
  const ExtractedFeatures a = Float({{1, 0, 0}, {0, 1, 0}});
  const ExtractedFeatures b = Float({{0, 0.8f, 0.6f}, {0.96f, 0.28f, 0}, {0, 0, 1}});
  const auto r = BruteForceMatcher(0.7, false).Match(a, b);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].trainIdx, 1);
  EXPECT_NEAR(r[0].distance, std::sqrt(0.04 * 0.04 + 0.28 * 0.28), 1e-6);
  EXPECT_EQ(r[1].trainIdx, 0);
  EXPECT_NEAR(r[1].distance, std::sqrt(0.04 + 0.36), 1e-6);  // second best: b1 at 1.2
}

TEST(BruteForceMatcher, Hamming2CountsTwoBitCells) {
  // 0b11 vs 0b00 is one differing 2-bit cell (Hamming2 1) but two bits (Hamming 2).
  ExtractedFeatures a = Binary({0}), b = Binary({2});
  EXPECT_FLOAT_EQ(BruteForceMatcher(1.0, false, MatchNorm::kHamming).Match(a, b)[0].distance, 2.0f);
  EXPECT_FLOAT_EQ(BruteForceMatcher(1.0, false, MatchNorm::kHamming2).Match(a, b)[0].distance, 1.0f);
}

TEST(BruteForceMatcher, EmptyInputsAndBadInput) {
  BruteForceMatcher m(0.7, false);
  ExtractedFeatures empty;
  empty.type = DescriptorType::kBinary;
  EXPECT_TRUE(m.Match(empty, Binary({1})).empty());
  EXPECT_THROW(m.Match(Binary({1}), Float({{1, 0}})), DataError);
  EXPECT_THROW(m.Match(Binary({1}), Binary({1, 2}), cv::Mat::ones(2, 2, CV_8U)), DataError);
  ExtractedFeatures broken = Binary({1, 2});
  broken.keypoints.pop_back();
  EXPECT_THROW(m.Match(broken, Binary({1})), DataError);
  EXPECT_THROW(BruteForceMatcher(0.0, false), ConfigError);
  EXPECT_THROW(BruteForceMatcher(1.5, false), ConfigError);
}

}  // namespace
}  // namespace dkvins::frontend
