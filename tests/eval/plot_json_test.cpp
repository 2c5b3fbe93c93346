#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "eval/eval_json.h"
#include "eval/plot.h"
#include "support/test_paths.h"
#include "test_trajectories.h"

namespace dkvins::eval {
namespace {

EvalResult SampleResult(Trajectory* gt_out) {
  const Trajectory gt = test::Lissajous(300);
  Trajectory est = gt;
  for (size_t i = 0; i < est.size(); ++i) est[i].T_W_B.t() += Vec3(0.02 * std::sin(0.1 * i), 0.01, 0);
  *gt_out = gt;
  return Evaluate(est, gt, EvalOptions{});
}

TEST(EvalJson, HoldsAllStatistics) {
  Trajectory gt;
  const EvalResult r = SampleResult(&gt);
  const nlohmann::json j = ToJson(r);
  for (const char* k : {"rmse", "mean", "median", "std", "min", "max", "sse", "count"}) {
    EXPECT_TRUE(j["ate"].contains(k)) << k;
    EXPECT_TRUE(j["rpe"].contains(k)) << k;
  }
  EXPECT_EQ(j["ate"]["count"], 300);
  EXPECT_EQ(j["matched"], 300);
  EXPECT_DOUBLE_EQ(j["ate"]["rmse"].get<double>(), r.ate.stats.rmse);
  EXPECT_EQ(j["options"]["alignment"], "se3");
  EXPECT_EQ(j["alignment"]["rotation_wxyz"].size(), 4u);
}

TEST(EvalPlot, WritesADrawnPng) {
  Trajectory gt;
  const EvalResult r = SampleResult(&gt);
  const auto p = dkvins::test::ScratchDir() / "plot.png";
  PlotTrajectories(p.string(), gt, r);
  EXPECT_FALSE(std::filesystem::exists(p.string() + ".tmp"));
  const cv::Mat img = cv::imread(p.string());
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 1400);
  EXPECT_EQ(img.rows, 1100);  // four panels: top and side views, translation and rotation error
  // Something beyond the white background was drawn, including the estimate colour.
  int coloured = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const cv::Vec3b c = img.at<cv::Vec3b>(y, x);
      coloured += (c[0] > 150 && c[2] < 80);  // bluish (BGR)
    }
  EXPECT_GT(coloured, 500);
  EXPECT_THROW(PlotTrajectories((dkvins::test::ScratchDir() / "missing" / "p.png").string(), gt, r), DataError);
}

// Several estimates: one plot, each in its own colour (the second one orange), rotation parts
// filled in (degrees).
TEST(EvalPlot, SeveralEstimatesInOnePlot) {
  Trajectory gt;
  const EvalResult a = SampleResult(&gt);
  Trajectory est = gt;
  for (size_t i = 0; i < est.size(); ++i) est[i].T_W_B.t() += Vec3(0, 0.03 * std::cos(0.05 * i), 0.02);
  EvalOptions unaligned;
  unaligned.alignment = Alignment::kNone;
  const EvalResult b = Evaluate(est, gt, unaligned);
  EXPECT_EQ(b.ate.rot_stats.count, 300);
  EXPECT_NEAR(b.ate.rot_stats.max, 0.0, 1e-9);  // positions only were perturbed, no alignment
  const auto p = dkvins::test::ScratchDir() / "plot2.png";
  PlotEvaluations(p.string(), gt, {{"first", &a}, {"second", &b}});
  const cv::Mat img = cv::imread(p.string());
  ASSERT_FALSE(img.empty());
  int blue = 0, orange = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const cv::Vec3b c = img.at<cv::Vec3b>(y, x);
      blue += (c[0] > 150 && c[2] < 80);
      orange += (c[2] > 200 && c[0] < 80 && c[1] > 80 && c[1] < 160);
    }
  EXPECT_GT(blue, 500);
  EXPECT_GT(orange, 500);
  EXPECT_THROW(PlotEvaluations(p.string(), gt, {}), DataError);
}

TEST(EvalPlot, NiceTicks) {
  EXPECT_EQ(NiceTicks(0, 10, 5), (std::vector<double>{0, 2, 4, 6, 8, 10}));
  const auto t = NiceTicks(-0.33, 0.71, 5);
  ASSERT_FALSE(t.empty());
  EXPECT_GE(t.front(), -0.33);
  EXPECT_LE(t.back(), 0.71);
}

}  // namespace
}  // namespace dkvins::eval
