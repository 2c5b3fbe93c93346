// KeypointModel: shapes and types of the outputs, values against the closed form of the tiny
// analytic model, parity with the Python reference outputs, and real exported models when built.
#include "learned/keypoint_model.h"

#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "learned/test_models.h"

namespace dkvins::learned {
namespace {

TEST(KeypointModel, TinyModelMatchesItsClosedForm) {
  DKVINS_REQUIRE_TINY_MODELS(dir);
  KeypointModel m((dir / "tiny_extractor.pt").string(), {});
  const cv::Mat img = test::PatternImage(48, 64);
  const auto out = m.Detect(img, 40, 0.1);
  ASSERT_EQ(out.size(), 40);
  ASSERT_EQ(out.descriptors.rows, 40);
  ASSERT_EQ(out.descriptors.cols, 4);
  ASSERT_EQ(out.descriptors.type(), CV_32F);
  ASSERT_EQ(out.score_map.size(), img.size());
  for (int i = 0; i < out.size(); ++i) {
    const auto& p = out.keypoints[i];
    const int x = static_cast<int>(p.x), y = static_cast<int>(p.y);
    ASSERT_EQ(p.x, x);
    const float v = img.at<uint8_t>(y, x) / 255.0f;
    EXPECT_NEAR(out.scores[i], v, 1e-6);
    if (i > 0) {
      EXPECT_GE(out.scores[i - 1], out.scores[i]);
    }
    // Local maximum of its 3x3 neighbourhood.
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int yy = y + dy, xx = x + dx;
        if (yy >= 0 && yy < img.rows && xx >= 0 && xx < img.cols) {
          EXPECT_LE(img.at<uint8_t>(yy, xx), img.at<uint8_t>(y, x));
        }
      }
    const float s = 1.0f / std::sqrt(2.0f);
    EXPECT_NEAR(out.descriptors.at<float>(i, 0), std::cos(p.x / 10) * s, 1e-5);
    EXPECT_NEAR(out.descriptors.at<float>(i, 1), std::sin(p.x / 10) * s, 1e-5);
    EXPECT_NEAR(out.descriptors.at<float>(i, 2), std::cos(p.y / 10) * s, 1e-5);
    EXPECT_NEAR(out.descriptors.at<float>(i, 3), std::sin(p.y / 10) * s, 1e-5);
    EXPECT_NEAR(cv::norm(out.descriptors.row(i)), 1.0, 1e-5);
  }
  EXPECT_NEAR(out.score_map.at<float>(10, 20), img.at<uint8_t>(10, 20) / 255.0f, 1e-7);
  // A high threshold keeps fewer.
  const auto few = m.Detect(img, 40, 0.97);
  for (float s : few.scores) EXPECT_GT(s, 0.97f);
  EXPECT_LT(few.size(), 40);
}

TEST(KeypointModel, ParityWithPythonReferenceOutputs) {
  DKVINS_REQUIRE_TINY_MODELS(dir);
  const auto ref = test::ReadReference(dir / "tiny_extractor_ref.bin");
  ASSERT_EQ(ref.size(), 4u);
  KeypointModel m((dir / "tiny_extractor.pt").string(), {});
  const auto out = m.Detect(test::PatternImage(48, 64), 50, 0.1);
  ASSERT_EQ(ref[0].shape, (std::vector<int64_t>{out.size(), 2}));
  ASSERT_EQ(ref[2].shape, (std::vector<int64_t>{out.size(), 4}));
  ASSERT_EQ(ref[3].shape, (std::vector<int64_t>{1, 1, 48, 64}));
  double worst = 0;
  for (int i = 0; i < out.size(); ++i) {
    worst = std::max({worst, double(std::abs(out.keypoints[i].x - ref[0].data[2 * i])),
                      double(std::abs(out.keypoints[i].y - ref[0].data[2 * i + 1])),
                      double(std::abs(out.scores[i] - ref[1].data[i]))});
    for (int j = 0; j < 4; ++j) worst = std::max(worst, double(std::abs(out.descriptors.at<float>(i, j) - ref[2].data[4 * i + j])));
  }
  for (int k = 0; k < 48 * 64; ++k) worst = std::max(worst, double(std::abs(out.score_map.ptr<float>()[k] - ref[3].data[k])));
  EXPECT_LT(worst, 1e-4);
}

TEST(KeypointModel, BadInputAndBrokenContractAreDataErrors) {
  DKVINS_REQUIRE_TINY_MODELS(dir);
  KeypointModel m((dir / "tiny_extractor.pt").string(), {});
  EXPECT_THROW(m.Detect(cv::Mat(), 10, 0.0), DataError);
  EXPECT_THROW(m.Detect(cv::Mat(8, 8, CV_8UC3), 10, 0.0), DataError);
  EXPECT_THROW(m.Detect(cv::Mat(8, 8, CV_8U, cv::Scalar(0)), 0, 0.0), DataError);
  KeypointModel bad((dir / "wrong_output.pt").string(), {});
  try {
    bad.Detect(test::PatternImage(16, 16), 10, 0.0);
    FAIL() << "expected DataError";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("keypoints must be [N,2]"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace dkvins::learned
