// Image checks and preprocessing (image_preprocess.h) shared by the trackers.
#include "frontend/image_preprocess.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace dkvins::frontend {
namespace {

Camera SmallCamera() {
  CameraIntrinsics k;
  k.width = 64;
  k.height = 48;
  k.fx = k.fy = 50.0;
  k.cx = 32.0;
  k.cy = 24.0;
  k.distortion = DistortionModel::kNone;
  k.coeffs.clear();
  return Camera(k);
}

// A dark ramp: values 10..41 across the columns.
cv::Mat DarkRamp() {
  cv::Mat m(48, 64, CV_8U);
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x) m.at<uchar>(y, x) = static_cast<uchar>(10 + x / 2);
  return m;
}

TEST(ImagePreprocess, CheckedGrayValidatesAndConvertsOnlyColour) {
  const Camera cam = SmallCamera();
  const cv::Mat img = DarkRamp();
  const cv::Mat g = CheckedGray(img, cam, "T", "left", 5);
  EXPECT_EQ(g.data, img.data);  // a gray image is passed on as it is (no copy)
  EXPECT_EQ(cv::norm(g, img, cv::NORM_INF), 0.0);
  cv::Mat bgr;
  cv::cvtColor(img, bgr, cv::COLOR_GRAY2BGR);
  EXPECT_EQ(cv::norm(CheckedGray(bgr, cam, "T", "left", 5), img, cv::NORM_INF), 0.0);
  try {
    CheckedGray(cv::Mat(10, 10, CV_8U), cam, "MyTracker", "right", 42);
    FAIL() << "expected DataError";
  } catch (const DataError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("MyTracker"), std::string::npos) << msg;
    EXPECT_NE(msg.find("right"), std::string::npos) << msg;
    EXPECT_NE(msg.find("t=42"), std::string::npos) << msg;
    EXPECT_NE(msg.find("10x10"), std::string::npos) << msg;
  }
  EXPECT_THROW(CheckedGray(cv::Mat(), cam, "T", "left", 0), DataError);
  EXPECT_THROW(CheckedGray(cv::Mat(48, 64, CV_32F), cam, "T", "left", 0), DataError);
  EXPECT_THROW(CheckedGray(cv::Mat(48, 64, CV_8UC2), cam, "T", "left", 0), DataError);
}

TEST(ImagePreprocess, ApplyNeverReturnsAViewOfItsInput) {
  // CheckedGray passes gray images on as views: the trackers keep only what Apply returns.
  const cv::Mat img = DarkRamp();
  for (const char* mode : {"none", "global", "clahe"})
    for (const double blur : {0.0, 1.0}) {
      FrontendOptions o;
      o.equalization = mode;
      o.blur_sigma = blur;
      EXPECT_NE(ImagePreprocessor(o).Apply(img).data, img.data) << mode << " blur " << blur;
    }
}

TEST(ImagePreprocess, EqualisationModesAndBlur) {
  const cv::Mat img = DarkRamp();
  FrontendOptions o;
  o.equalization = "none";
  const cv::Mat none = ImagePreprocessor(o).Apply(img);
  EXPECT_EQ(cv::norm(none, img, cv::NORM_INF), 0.0);
  EXPECT_NE(none.data, img.data);
  // Global histogram equalisation stretches the 10..41 ramp to (nearly) the full range.
  o.equalization = "global";
  double lo = 0, hi = 0;
  cv::minMaxLoc(ImagePreprocessor(o).Apply(img), &lo, &hi);
  EXPECT_LT(lo, 10.0);
  EXPECT_EQ(hi, 255.0);
  // CLAHE also raises the contrast, by less (clip limit).
  o.equalization = "clahe";
  cv::minMaxLoc(ImagePreprocessor(o).Apply(img), &lo, &hi);
  EXPECT_GT(hi - lo, 31.0 + 10.0);  // measured 48
  // equalize: false overrides the mode.
  o.equalize = false;
  EXPECT_EQ(cv::norm(ImagePreprocessor(o).Apply(img), img, cv::NORM_INF), 0.0);
  // Blur: a single bright pixel spreads to its neighbours; the sum is kept.
  cv::Mat dot(48, 64, CV_8U, cv::Scalar(0));
  dot.at<uchar>(24, 32) = 200;
  o = FrontendOptions();
  o.equalization = "none";
  o.blur_sigma = 1.0;
  const cv::Mat b = ImagePreprocessor(o).Apply(dot);
  EXPECT_LT(b.at<uchar>(24, 32), 200 * 0.2);  // 1 / (2 pi sigma^2) = 0.16 of the energy stays
  EXPECT_GT(b.at<uchar>(24, 33), 10);
  EXPECT_NEAR(cv::sum(b)[0], 200.0, 8.0);
}

}  // namespace
}  // namespace dkvins::frontend
