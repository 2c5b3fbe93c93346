// LightGlueMatcher over the tiny analytic matcher model: index mapping, distance = 1 - score,
// allowed mask, geometric_quality.
#include "frontend/lightglue_matcher.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "learned/test_models.h"

namespace dkvins::frontend {
namespace {

ExtractedFeatures Features(const std::vector<std::vector<float>>& rows) {
  ExtractedFeatures f;
  f.image_size = {64, 48};
  f.descriptors = cv::Mat(static_cast<int>(rows.size()), static_cast<int>(rows[0].size()), CV_32F);
  for (int i = 0; i < f.descriptors.rows; ++i) {
    for (int j = 0; j < f.descriptors.cols; ++j) f.descriptors.at<float>(i, j) = rows[i][j];
    f.descriptors.row(i) /= cv::norm(f.descriptors.row(i));
    f.keypoints.emplace_back(cv::Point2f(float(i), 1.f), 8.f);
  }
  return f;
}

TEST(LightGlueMatcher, MapsModelMatches) {
  DKVINS_REQUIRE_TINY_MODELS(dir);
  auto model = std::make_shared<const learned::LightGlueModel>((dir / "tiny_matcher.pt").string(),
                                                               learned::TorchModelOptions{});
  LightGlueMatcher m(model, learned::LightGlueParams{});
  EXPECT_TRUE(m.geometric_quality());
  const auto a = Features({{1, 0, 0}, {0, 1, 0}, {0, 0, 1}});
  const auto b = Features({{0, 0, 1}, {0, 1, 0.1f}, {1, 0, 0}});
  auto matches = m.Match(a, b);
  ASSERT_EQ(matches.size(), 3u);
  EXPECT_EQ(matches[0].trainIdx, 2);
  EXPECT_EQ(matches[1].trainIdx, 1);
  EXPECT_EQ(matches[2].trainIdx, 0);
  EXPECT_NEAR(matches[0].distance, 0.0, 1e-6);
  EXPECT_NEAR(matches[1].distance, 1.0 - 1.0 / std::sqrt(1.01), 1e-6);
  EXPECT_EQ(m.last_layers_used(), 2);
  cv::Mat allowed(3, 3, CV_8U, cv::Scalar(1));
  allowed.at<uint8_t>(1, 1) = 0;
  matches = m.Match(a, b, allowed);
  ASSERT_EQ(matches.size(), 2u);
  for (const auto& mt : matches) EXPECT_NE(mt.queryIdx, 1);
  EXPECT_THROW(m.Match(a, b, cv::Mat(2, 3, CV_8U)), DataError);
  ExtractedFeatures empty;
  EXPECT_TRUE(m.Match(a, empty).empty());
}

}  // namespace
}  // namespace dkvins::frontend
