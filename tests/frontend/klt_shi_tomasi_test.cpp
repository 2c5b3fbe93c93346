// DetectShiTomasiInMask (the KLT tracker's corner detector) against cv::goodFeaturesToTrack.
#include "frontend/shi_tomasi.h"

#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace dkvins {
namespace {

cv::Mat TexturedImage(unsigned seed) {
  std::mt19937 rng(seed);
  cv::Mat img(480, 752, CV_8UC1, cv::Scalar(120));
  std::uniform_int_distribution<int> x(0, 751), y(0, 479), r(2, 14), g(0, 255);
  for (int i = 0; i < 1500; ++i)
    cv::circle(img, cv::Point(x(rng), y(rng)), r(rng), cv::Scalar(g(rng)), cv::FILLED, cv::LINE_AA);
  for (int i = 0; i < 200; ++i) {
    const cv::Point p(x(rng), y(rng));
    cv::rectangle(img, p, p + cv::Point(r(rng), r(rng)), cv::Scalar(g(rng)), cv::FILLED);
  }
  cv::GaussianBlur(img, img, cv::Size(3, 3), 0.8);
  return img;
}

// The tracker's mask: image minus a border, minus discs around tracked features.
cv::Mat TrackerMask(const cv::Mat& img, int discs, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> x(0, img.cols - 1), y(0, img.rows - 1);
  cv::Mat mask(img.size(), CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(2, 2, img.cols - 4, img.rows - 4)).setTo(255);
  for (int i = 0; i < discs; ++i) cv::circle(mask, cv::Point(x(rng), y(rng)), 30, cv::Scalar(0), cv::FILLED);
  return mask;
}

void ExpectSameAsOpenCv(const cv::Mat& img, const cv::Mat& mask, int max_corners, double quality, double min_distance) {
  std::vector<cv::Point2f> expected;
  cv::goodFeaturesToTrack(img, expected, max_corners, quality, min_distance, mask);
  const auto got = DetectShiTomasiInMask(img, mask, max_corners, quality, min_distance);
  ASSERT_EQ(got.size(), expected.size());
  for (size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i], expected[i]) << "corner " << i;
}

TEST(KltShiTomasi, SameCornersAsGoodFeaturesToTrackUnderTrackerMasks) {
  const cv::Mat img = TexturedImage(3);
  int nonempty = 0;
  for (int discs : {0, 40, 120, 200}) {
    const cv::Mat mask = TrackerMask(img, discs, 10 + discs);
    SCOPED_TRACE(discs);
    ExpectSameAsOpenCv(img, mask, 150, 0.01, 30.0);
    ExpectSameAsOpenCv(img, mask, 20, 0.01, 30.0);
    ExpectSameAsOpenCv(img, mask, 500, 0.05, 0.0);  // no spacing
    nonempty += !DetectShiTomasiInMask(img, mask, 150, 0.01, 30.0).empty();
  }
  EXPECT_EQ(nonempty, 4);  // the comparison was not between empty lists
}

TEST(KltShiTomasi, MaskRegionsTouchingTheImageEdgeAndOddSizes) {
  // Mask open only at the corners and edges of an image whose size is not a multiple of a cell.
  cv::Mat img = TexturedImage(5)(cv::Rect(0, 0, 701, 455)).clone();
  cv::Mat mask(img.size(), CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(0, 0, 90, 70)).setTo(255);
  mask(cv::Rect(img.cols - 50, img.rows - 33, 50, 33)).setTo(255);
  mask(cv::Rect(300, img.rows - 5, 200, 5)).setTo(255);
  ExpectSameAsOpenCv(img, mask, 100, 0.01, 10.0);
}

TEST(KltShiTomasi, EmptyMaskOrFlatImageGiveNoCorners) {
  const cv::Mat img = TexturedImage(7);
  EXPECT_TRUE(DetectShiTomasiInMask(img, cv::Mat::zeros(img.size(), CV_8UC1), 150, 0.01, 30.0).empty());
  const cv::Mat flat(img.size(), CV_8UC1, cv::Scalar(90));
  EXPECT_TRUE(DetectShiTomasiInMask(flat, cv::Mat(img.size(), CV_8UC1, cv::Scalar(255)), 150, 0.01, 30.0).empty());
}

}  // namespace
}  // namespace dkvins
