#include <gtest/gtest.h>

#include "core/error.h"
#include "frontend/feature_extractor.h"

namespace dkvins::frontend {

TEST(BinarizeDescriptors, SignBitsPackedLsbFirst) {
  cv::Mat d = (cv::Mat_<float>(2, 10) << 1, -1, 0.5f, 0, -2, 3, 0.1f, -0.1f, 7, -7,  //
               -1, -1, -1, -1, -1, -1, -1, -1, -1, 2);
  const cv::Mat b = BinarizeDescriptors(d);
  ASSERT_EQ(b.type(), CV_8U);
  ASSERT_EQ(b.rows, 2);
  ASSERT_EQ(b.cols, 2);
  EXPECT_EQ(b.at<unsigned char>(0, 0), 0b01100101);  // dims 0, 2, 5, 6 positive
  EXPECT_EQ(b.at<unsigned char>(0, 1), 0b00000001);  // dim 8
  EXPECT_EQ(b.at<unsigned char>(1, 0), 0);
  EXPECT_EQ(b.at<unsigned char>(1, 1), 0b00000010);  // dim 9
}

TEST(BinarizeDescriptors, RejectsNonFloat) {
  cv::Mat d = cv::Mat::ones(2, 8, CV_8U);
  EXPECT_THROW(BinarizeDescriptors(d), DataError);
}

}  // namespace dkvins::frontend
