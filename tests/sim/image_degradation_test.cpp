#include "sim/image_degradation.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/error.h"

namespace dkvins::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Second moments of a (blurred) dot: orientation and length of the streak. A uniform segment of
// length L has variance L^2 / 12 along it; bilinear splatting and 1-px sampling add ~1/6 px^2.
struct Streak {
  double sum = 0, angle_deg = 0, length = 0, width_var = 0, cx = 0, cy = 0;
};
Streak Measure(const cv::Mat& img) {
  Streak s;
  double sx = 0, sy = 0;
  for (int r = 0; r < img.rows; ++r)
    for (int c = 0; c < img.cols; ++c) {
      const double w = img.type() == CV_32F ? img.at<float>(r, c) : img.at<std::uint8_t>(r, c);
      s.sum += w, sx += w * c, sy += w * r;
    }
  s.cx = sx / s.sum, s.cy = sy / s.sum;
  double xx = 0, yy = 0, xy = 0;
  for (int r = 0; r < img.rows; ++r)
    for (int c = 0; c < img.cols; ++c) {
      const double w = img.type() == CV_32F ? img.at<float>(r, c) : img.at<std::uint8_t>(r, c);
      xx += w * (c - s.cx) * (c - s.cx), yy += w * (r - s.cy) * (r - s.cy), xy += w * (c - s.cx) * (r - s.cy);
    }
  xx /= s.sum, yy /= s.sum, xy /= s.sum;
  const double tr = xx + yy, det = xx * yy - xy * xy, disc = std::sqrt(std::max(0.0, tr * tr / 4 - det));
  const double l1 = tr / 2 + disc, l2 = tr / 2 - disc;
  // Screen angle: y axis flipped.
  s.angle_deg = 0.5 * std::atan2(-2 * xy, xx - yy) * 180.0 / kPi;
  s.length = std::sqrt(12.0 * std::max(0.0, l1 - 1.0 / 6.0));
  s.width_var = l2;
  return s;
}

TEST(MotionBlurKernel, SumsToOneAndHasLengthAndAngle) {
  for (double len : {3.0, 4.5, 9.0, 15.25})
    for (double ang : {0.0, 30.0, 90.0, -45.0, 120.0}) {
      const cv::Mat k = MotionBlurKernel(len, ang);
      ASSERT_EQ(k.type(), CV_32F);
      ASSERT_EQ(k.rows % 2, 1);
      EXPECT_NEAR(cv::sum(k)[0], 1.0, 1e-5);
      const Streak s = Measure(k);
      EXPECT_NEAR(s.cx, k.cols / 2, 1e-3) << len << " " << ang;
      EXPECT_NEAR(s.cy, k.rows / 2, 1e-3);
      EXPECT_NEAR(s.length, len, 0.15) << len << " " << ang;
      double dang = s.angle_deg - ang;
      while (dang > 90) dang -= 180;
      while (dang < -90) dang += 180;
      EXPECT_NEAR(dang, 0.0, 4.0 / len) << len << " " << ang;  // splatting bias shrinks with length
      EXPECT_LT(s.width_var, 0.3);
    }
  const cv::Mat id = MotionBlurKernel(0.0, 10.0);
  EXPECT_EQ(id.rows, 1);
  EXPECT_FLOAT_EQ(id.at<float>(0, 0), 1.0f);
}

TEST(DegradeImage, BlurredDotIsAStreakOfTheRightLengthAndAngle) {
  cv::Mat img = cv::Mat::zeros(101, 101, CV_8UC1);
  img.at<std::uint8_t>(50, 50) = 255;
  DegradationSpec spec = ParseDegradationSpec("blur=9,angle=30");
  // The 8-bit output quantizes the streak (~28 grey levels per pixel): looser bounds than above.
  const cv::Mat out = DegradeImage(img, spec, 0, 0);
  const Streak s = Measure(out);
  EXPECT_NEAR(s.sum, 255.0, 12.0);  // energy kept (up to rounding of ~10 pixels)
  EXPECT_NEAR(s.cx, 50.0, 0.1);
  EXPECT_NEAR(s.cy, 50.0, 0.1);
  EXPECT_NEAR(s.length, 9.0, 0.6);
  EXPECT_NEAR(s.angle_deg, 30.0, 2.0);
  // The streak goes up-right on screen: the pixel 4 px along (cos30, -sin30) is lit, the mirror
  // direction across the x axis is dark.
  EXPECT_GT(out.at<std::uint8_t>(50 - 2, 50 + 3), 0);
  EXPECT_EQ(out.at<std::uint8_t>(50 + 2, 50 + 3), 0);
  // Nothing beyond the half length.
  EXPECT_EQ(out.at<std::uint8_t>(50 - 4, 50 + 7), 0);
}

TEST(DegradeImage, GammaAndGainChangeTheMeanAsPredicted) {
  cv::Mat img(64, 64, CV_8UC1);
  for (int r = 0; r < img.rows; ++r)
    for (int c = 0; c < img.cols; ++c) img.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>((r * 64 + c) % 256);
  const DegradationSpec spec = ParseDegradationSpec("gamma=2.2,gain=0.3");
  const cv::Mat out = DegradeImage(img, spec, 3, 0);
  double expected = 0;
  for (int v = 0; v < 256; ++v) expected += 255.0 * 0.3 * std::pow(v / 255.0, 2.2);
  expected /= 256.0;
  EXPECT_NEAR(cv::mean(out)[0], expected, 0.3);  // rounding only
  EXPECT_LT(cv::mean(out)[0], 0.2 * cv::mean(img)[0]);
  // gain alone is linear
  const cv::Mat half = DegradeImage(img, ParseDegradationSpec("gain=0.5"), 0, 0);
  EXPECT_NEAR(cv::mean(half)[0], 0.5 * cv::mean(img)[0], 0.3);
}

TEST(DegradeImage, NoiseSigmaMatches) {
  const cv::Mat img(200, 200, CV_8UC1, cv::Scalar(128));
  for (double sigma : {2.0, 4.0, 10.0}) {
    DegradationSpec spec;
    spec.label = "noise";
    spec.noise = sigma;
    const cv::Mat out = DegradeImage(img, spec, 7, 1);
    cv::Scalar mean, sd;
    cv::meanStdDev(out, mean, sd);
    EXPECT_NEAR(mean[0], 128.0, 4.0 * sigma / 200.0);  // 4 standard errors
    // Rounding adds 1/12 grey level^2.
    EXPECT_NEAR(sd[0], std::sqrt(sigma * sigma + 1.0 / 12.0), 0.03 * sigma);
  }
  // Shot noise: variance = shot * signal + read^2.
  const DegradationSpec low = ParseDegradationSpec("gain=0.25,shot=1,read=2");
  const cv::Mat out = DegradeImage(img, low, 0, 0);
  cv::Scalar mean, sd;
  cv::meanStdDev(out, mean, sd);
  EXPECT_NEAR(mean[0], 32.0, 0.1);
  EXPECT_NEAR(sd[0], std::sqrt(32.0 + 4.0 + 1.0 / 12.0), 0.15);
}

TEST(DegradeImage, SameSeedSameBytesOtherFrameOtherNoise) {
  cv::Mat img(120, 160, CV_8UC1);
  cv::randu(img, 0, 255);
  const DegradationSpec spec = ParseDegradationSpec("blur=5.5,angle=10,gamma=1.5,gain=0.6,shot=1,read=1,noise=3,seed=42");
  const cv::Mat a = DegradeImage(img, spec, 5, 0), b = DegradeImage(img, spec, 5, 0);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a, DegradeImage(img, spec, 6, 0), cv::NORM_L1), 0.0);  // next frame
  EXPECT_GT(cv::norm(a, DegradeImage(img, spec, 5, 1), cv::NORM_L1), 0.0);  // other camera
  DegradationSpec other = spec;
  other.seed = 43;
  EXPECT_GT(cv::norm(a, DegradeImage(img, other, 5, 0), cv::NORM_L1), 0.0);
  EXPECT_NE(FrameSeed(1, 0, 0), FrameSeed(1, 1, 0));
  // clean is a copy
  const cv::Mat c = DegradeImage(img, ParseDegradationSpec("clean"), 0, 0);
  EXPECT_EQ(cv::norm(c, img, cv::NORM_INF), 0.0);
}

TEST(ParseDegradationSpec, ParsesKeysAndLists) {
  const DegradationSpec s = ParseDegradationSpec(" blur=9, angle=30,gamma=2.2,gain=0.3,noise=4 ");
  EXPECT_EQ(s.label, "blur=9, angle=30,gamma=2.2,gain=0.3,noise=4");
  EXPECT_DOUBLE_EQ(s.blur_length_px, 9);
  EXPECT_DOUBLE_EQ(s.blur_angle_deg, 30);
  EXPECT_DOUBLE_EQ(s.gamma, 2.2);
  EXPECT_DOUBLE_EQ(s.gain, 0.3);
  EXPECT_DOUBLE_EQ(s.noise, 4);
  EXPECT_TRUE(ParseDegradationSpec("clean").IsClean());
  const auto list = ParseDegradationList("blur=5;gamma=2,gain=0.4;;noise=3");
  ASSERT_EQ(list.size(), 3u);
  EXPECT_DOUBLE_EQ(list[1].gain, 0.4);
}

void ExpectErrorNaming(const std::string& spec, const std::string& needle) {
  try {
    ParseDegradationSpec(spec);
    ADD_FAILURE() << spec << " parsed";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(ParseDegradationSpec, BadSpecsNameTheToken) {
  ExpectErrorNaming("blur=9,bogus=1", "'bogus=1'");
  ExpectErrorNaming("blur=abc", "'blur=abc'");
  ExpectErrorNaming("blur=9,angle", "'angle'");
  ExpectErrorNaming("blur=-3", "'blur=-3'");
  ExpectErrorNaming("gamma=0", "'gamma=0'");
  ExpectErrorNaming("gain=nan", "'gain=nan'");
  ExpectErrorNaming("noise=4,,blur=2", "empty token");
  ExpectErrorNaming("seed=1.5", "'seed=1.5'");
  EXPECT_THROW(ParseDegradationList("blur=3;blur=x"), ConfigError);
}

TEST(DegradeImage, RejectsBadInput) {
  DegradationSpec bad;
  bad.gamma = -1;
  EXPECT_THROW(DegradeImage(cv::Mat(4, 4, CV_8UC1, cv::Scalar(1)), bad, 0, 0), ConfigError);
  EXPECT_THROW(DegradeImage(cv::Mat(4, 4, CV_32F, cv::Scalar(1)), ParseDegradationSpec("noise=1"), 0, 0), DataError);
  EXPECT_TRUE(DegradeImage(cv::Mat(), ParseDegradationSpec("noise=1"), 0, 0).empty());
}

}  // namespace
}  // namespace dkvins::sim
