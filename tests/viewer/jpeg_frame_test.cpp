// The image panel's encoder (viewer/jpeg_frame.h): downscaling, and the bound on encodings per second.
#include "viewer/jpeg_frame.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <thread>

namespace dkvins::viewer {
namespace {

TEST(JpegFrame, DownscalesToTheMaxWidthKeepingTheAspect) {
  const cv::Mat img(480, 752, CV_8UC1, cv::Scalar(90));
  const std::string jpeg = EncodeJpeg(img, 376, 80);
  const cv::Mat back = cv::imdecode(std::vector<uchar>(jpeg.begin(), jpeg.end()), cv::IMREAD_GRAYSCALE);
  EXPECT_EQ(back.cols, 376);
  EXPECT_EQ(back.rows, 240);
  EXPECT_TRUE(EncodeJpeg(cv::Mat(), 376, 80).empty());
}

TEST(JpegFrame, CacheEncodesAtMostMaxHzAndServesThePreviousPictureMeanwhile) {
  JpegCache cache(480, 80, 10);  // at most one encoding per 100 ms
  const cv::Mat dark(48, 64, CV_8UC1, cv::Scalar(10)), bright(48, 64, CV_8UC1, cv::Scalar(240));
  std::uint64_t served = 0;
  const std::string first = cache.Get(dark, 1, &served);
  EXPECT_EQ(served, 1u);
  EXPECT_EQ(cache.Get(bright, 2, &served), first);  // too soon: still frame 1
  EXPECT_EQ(served, 1u);
  std::this_thread::sleep_for(std::chrono::milliseconds(120));
  EXPECT_NE(cache.Get(bright, 2, &served), first);
  EXPECT_EQ(served, 2u);
}

}  // namespace
}  // namespace dkvins::viewer
