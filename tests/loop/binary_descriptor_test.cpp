#include "loop/binary_descriptor.h"

#include <random>

#include <gtest/gtest.h>

#include "core/error.h"

namespace dkvins::loop {
namespace {

cv::Mat RandomBytes(int rows, int cols, unsigned seed) {
  std::mt19937 rng(seed);
  cv::Mat m(rows, cols, CV_8U);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) m.at<unsigned char>(r, c) = static_cast<unsigned char>(rng() & 0xff);
  return m;
}

TEST(BinaryDescriptor, OrbAndBinarizedRowsRoundTrip) {
  for (int bytes : {32, 16}) {
    const cv::Mat m = RandomBytes(20, bytes, 3);
    const DescriptorSet s = DescriptorSet::FromMat(m);
    EXPECT_EQ(s.bits(), bytes * 8);
    EXPECT_EQ(s.size(), 20u);
    EXPECT_EQ(cv::norm(s.ToMat(), m, cv::NORM_L1), 0.0);
  }
}

TEST(BinaryDescriptor, BitLayoutIsBytesLsbFirst) {
  cv::Mat m = cv::Mat::zeros(1, 16, CV_8U);
  m.at<unsigned char>(0, 0) = 0x01;  // bit 0
  m.at<unsigned char>(0, 9) = 0x80;  // bit 9*8+7 = 79
  const DescriptorSet s = DescriptorSet::FromMat(m);
  for (int b = 0; b < 128; ++b) EXPECT_EQ(s.Bit(0, b), b == 0 || b == 79) << b;
  EXPECT_EQ(s[0][0], 1u);
  EXPECT_EQ(s[0][1], 1ull << 15);
}

TEST(BinaryDescriptor, HammingMatchesOpenCv) {
  const cv::Mat m = RandomBytes(50, 32, 5);
  const DescriptorSet s = DescriptorSet::FromMat(m);
  for (int i = 0; i < 50; ++i)
    for (int j = 0; j < 50; ++j)
      EXPECT_EQ(s.Distance(i, j), static_cast<int>(cv::norm(m.row(i), m.row(j), cv::NORM_HAMMING)));
}

TEST(BinaryDescriptor, OddByteCountIsZeroPadded) {
  const cv::Mat m = RandomBytes(3, 61, 7);  // AKAZE/MLDB size
  const DescriptorSet s = DescriptorSet::FromMat(m);
  EXPECT_EQ(s.bits(), 512);
  for (std::size_t i = 0; i < 3; ++i)
    for (int b = 61 * 8; b < 512; ++b) EXPECT_FALSE(s.Bit(i, b));
  EXPECT_EQ(cv::norm(s.ToMat().colRange(0, 61), m, cv::NORM_L1), 0.0);
}

TEST(BinaryDescriptor, BadInputThrows) {
  EXPECT_THROW(DescriptorSet::FromMat(cv::Mat::zeros(2, 8, CV_32F)), DataError);
  EXPECT_THROW(DescriptorSet(100), DataError);
  DescriptorSet a(256), b(128, 1);
  EXPECT_THROW(a.Append(b), DataError);
  EXPECT_TRUE(DescriptorSet::FromMat(cv::Mat()).empty());
  EXPECT_EQ(DescriptorSet::FromMat(cv::Mat(), 256).bits(), 256);
}

TEST(BinaryDescriptor, BitwiseMajority) {
  // Three 64-bit descriptors (padded to one word): bit j of the majority set iff >= 2 of 3 have it.
  DescriptorSet s(64, 4);
  s[0][0] = 0b1100;
  s[1][0] = 0b1010;
  s[2][0] = 0b0110;
  s[3][0] = ~0ull;
  std::uint64_t out = 0;
  BitwiseMajority(s, {0, 1, 2}, &out);
  EXPECT_EQ(out, 0b1110u);
  // Ties (2 of 4) give 0: bits 1, 2, 3 are set in 3 of 4, bit 0 and bits >= 4 in 1 of 4.
  BitwiseMajority(s, {0, 1, 2, 3}, &out);
  EXPECT_EQ(out, 0b1110u);
  BitwiseMajority(s, {0, 1}, &out);  // bit 3 in both; bits 1, 2 in one of two (tie -> 0)
  EXPECT_EQ(out, 0b1000u);
  // Random check against a per-bit count.
  const DescriptorSet r = DescriptorSet::FromMat(RandomBytes(9, 32, 11));
  std::vector<std::uint64_t> maj(4);
  BitwiseMajority(r, {0, 1, 2, 3, 4, 5, 6, 7, 8}, maj.data());
  for (int b = 0; b < 256; ++b) {
    int ones = 0;
    for (std::size_t i = 0; i < 9; ++i) ones += r.Bit(i, b);
    EXPECT_EQ(((maj[b / 64] >> (b % 64)) & 1u) != 0, ones >= 5) << b;
  }
}

}  // namespace
}  // namespace dkvins::loop
