// LightGlueModel against the tiny analytic matcher (mutual NN on cosine, score threshold).
#include "learned/lightglue_model.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "learned/test_models.h"

namespace dkvins::learned {
namespace {

cv::Mat UnitRows(const std::vector<std::vector<float>>& rows) {
  cv::Mat m(static_cast<int>(rows.size()), static_cast<int>(rows[0].size()), CV_32F);
  for (int i = 0; i < m.rows; ++i) {
    for (int j = 0; j < m.cols; ++j) m.at<float>(i, j) = rows[i][j];
    m.row(i) /= cv::norm(m.row(i));
  }
  return m;
}

TEST(LightGlueModel, TinyMatcherGivesMutualMatchesAndLayers) {
  DKVINS_REQUIRE_TINY_MODELS(dir);
  LightGlueModel m((dir / "tiny_matcher.pt").string(), {});
  const std::vector<cv::Point2f> k0 = {{1, 1}, {2, 2}, {3, 3}}, k1 = {{1, 1}, {2, 2}};
  const cv::Mat d0 = UnitRows({{1, 0, 0}, {0, 1, 0}, {0, 0, 1}});
  const cv::Mat d1 = UnitRows({{0, 1, 0.1f}, {1, 0.2f, 0}});
  LightGlueParams p;
  auto r = m.Match(k0, k1, d0, d1, {64, 48}, p);
  ASSERT_EQ(r.matches.size(), 2u);
  EXPECT_EQ(r.matches[0], cv::Vec2i(0, 1));
  EXPECT_EQ(r.matches[1], cv::Vec2i(1, 0));
  EXPECT_NEAR(r.scores[0], 1.0 / std::sqrt(1.04), 1e-6);
  EXPECT_EQ(r.layers_used, 2);
  p.depth_confidence = -1;
  p.filter_threshold = 0.99;
  r = m.Match(k0, k1, d0, d1, {64, 48}, p);
  EXPECT_EQ(r.layers_used, 3);
  EXPECT_EQ(r.matches.size(), 1u);  // only the 0.995 match survives the threshold
  // Empty sets match nothing without calling the model.
  EXPECT_TRUE(m.Match({}, k1, cv::Mat(0, 3, CV_32F), d1, {64, 48}, p).matches.empty());
}

TEST(LightGlueModel, BadInputIsADataError) {
  DKVINS_REQUIRE_TINY_MODELS(dir);
  LightGlueModel m((dir / "tiny_matcher.pt").string(), {});
  const std::vector<cv::Point2f> k = {{1, 1}};
  const cv::Mat d = UnitRows({{1, 0}});
  EXPECT_THROW(m.Match(k, k, d, UnitRows({{1, 0, 0}}), {8, 8}, {}), DataError);  // widths differ
  EXPECT_THROW(m.Match(k, {{1, 1}, {2, 2}}, d, d, {8, 8}, {}), DataError);      // rows != keypoints
  EXPECT_THROW(m.Match(k, k, d, d, {0, 8}, {}), DataError);
}

}  // namespace
}  // namespace dkvins::learned
