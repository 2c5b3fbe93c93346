// LearnedExtractor: the budget is spread over a grid (no cell holds more than the water-filling
// quota), the mask is honoured, and outputs are index-aligned float descriptors. Uses the tiny
// analytic model (tests/learned/make_test_models.py) and, when exported, the real XFeat.
#include "frontend/learned_extractor.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "learned/test_models.h"

namespace dkvins::frontend {
namespace {

std::vector<int> CellCounts(const ExtractedFeatures& f, int cell, cv::Size size) {
  const int cols = (size.width + cell - 1) / cell, rows = (size.height + cell - 1) / cell;
  std::vector<int> c(cols * rows, 0);
  for (const auto& k : f.keypoints) ++c[(int(k.pt.y + 0.5f) / cell) * cols + int(k.pt.x + 0.5f) / cell];
  return c;
}

TEST(SpreadOverGrid, WaterFillingQuota) {
  // Cell 0 has 10 strong candidates, cells 1 and 2 have 2 weak ones each; budget 8 -> quota 4.
  std::vector<float> s;
  std::vector<int> c;
  for (int i = 0; i < 10; ++i) { s.push_back(1.0f - 0.01f * i); c.push_back(0); }
  for (int i = 0; i < 4; ++i) { s.push_back(0.1f - 0.01f * i); c.push_back(1 + i / 2); }
  const auto keep = SpreadOverGrid(s, c, 3, 8);
  ASSERT_EQ(keep.size(), 8u);
  int in0 = 0;
  for (int i : keep) in0 += c[i] == 0;
  EXPECT_EQ(in0, 4);  // the strong cell keeps only its quota, its best four
  for (int k = 0; k < 4; ++k) EXPECT_EQ(keep[k], k);
  // Fewer candidates than the budget: all of them, by score.
  EXPECT_EQ(SpreadOverGrid(s, c, 3, 100).size(), s.size());
}

TEST(RefineSubpixel, SoftArgmaxOfTheWindowByHand) {
  cv::Mat m(9, 9, CV_32F, cv::Scalar(0));
  // Peak at (4, 4) with neighbours (5, 4) = 0.5 and (4, 3) = 0.25, a negative value at (3, 5)
  // (weighs 0) and a far value outside the 3x3 window.
  m.at<float>(4, 4) = 1.0f;
  m.at<float>(4, 5) = 0.5f;
  m.at<float>(3, 4) = 0.25f;
  m.at<float>(5, 3) = -2.0f;
  m.at<float>(4, 7) = 3.0f;
  // Radius 1 around round(4.3, 3.8) = (4, 4): sum w = 1.75, x = (4 + 2.5 + 1) / 1.75,
  // y = (4 + 2 + 0.75) / 1.75.
  const cv::Point2f r = RefineSubpixel(m, {4.3f, 3.8f}, 1);
  EXPECT_NEAR(r.x, 7.5 / 1.75, 1e-6);
  EXPECT_NEAR(r.y, 6.75 / 1.75, 1e-6);
  // Radius 0 and an all-zero window keep the point; the window is clipped at the border.
  EXPECT_EQ(RefineSubpixel(m, {4.3f, 3.8f}, 0), cv::Point2f(4.3f, 3.8f));
  EXPECT_EQ(RefineSubpixel(m, {0.f, 8.f}, 1), cv::Point2f(0.f, 8.f));
  m.at<float>(0, 0) = 2.0f;
  m.at<float>(0, 1) = 2.0f;
  const cv::Point2f c = RefineSubpixel(m, {0.f, 0.f}, 2);
  EXPECT_NEAR(c.x, 0.5, 1e-6);
  EXPECT_NEAR(c.y, 0.0, 1e-6);
}

TEST(LearnedExtractor, ScoreFloorKeepsWeakCandidatesOutOfTheGrid) {
  DKVINS_REQUIRE_TINY_MODELS(dir);
  auto model = std::make_shared<const learned::KeypointModel>((dir / "tiny_extractor.pt").string(),
                                                              learned::TorchModelOptions{});
  const cv::Mat img = test::PatternImage(192, 256);
  const int budget = 40;
  LearnedExtractorOptions o;
  o.grid_cell_px = 32;
  o.candidate_factor = 8;
  const auto all = learned::KeypointModel((dir / "tiny_extractor.pt").string(), {}).Detect(img, 8 * budget, 0.0);
  ASSERT_GT(all.size(), budget);
  std::vector<float> s = all.scores;
  std::sort(s.begin(), s.end(), std::greater<float>());
  for (double ratio : {0.0, 0.5, 1.0}) {
    o.min_score_ratio = ratio;
    const auto f = LearnedExtractor(model, o).Extract(img, budget);
    ASSERT_EQ(f.size(), budget);
    for (const auto& k : f.keypoints) EXPECT_GE(k.response, static_cast<float>(ratio) * s[budget - 1]);
    // Ratio 1: exactly the top-k by score (no weaker candidate may fill a sparse cell).
    if (ratio == 1.0) {
      for (int i = 0; i < budget; ++i) EXPECT_EQ(f.keypoints[i].response, s[i]);
    }
  }
  o.min_score_ratio = 1.5;
  EXPECT_THROW(LearnedExtractor(model, o), ConfigError);
  o.min_score_ratio = 0.0;
  o.subpixel_radius = -1;
  EXPECT_THROW(LearnedExtractor(model, o), ConfigError);
}

TEST(LearnedExtractor, SpreadsTheBudgetAndHonoursTheMask) {
  DKVINS_REQUIRE_TINY_MODELS(dir);
  auto model = std::make_shared<const learned::KeypointModel>((dir / "tiny_extractor.pt").string(),
                                                              learned::TorchModelOptions{});
  LearnedExtractorOptions o;
  o.name = "tiny";
  o.grid_cell_px = 32;
  o.candidate_factor = 16;  // enough candidates that every cell has some
  LearnedExtractor ex(model, o);
  EXPECT_EQ(ex.descriptor_type(), DescriptorType::kFloat);
  // Bright blob top-left (would win every top-k) on the pattern elsewhere.
  cv::Mat img = test::PatternImage(192, 256) / 2;
  for (int y = 2; y < 64; y += 8)
    for (int x = 2; x < 64; x += 8) img.at<uint8_t>(y, x) = static_cast<uint8_t>(200 + (x + y) % 50);
  const int budget = 96;  // 8 x 6 cells of 32 px -> 2 per cell
  const auto f = ex.Extract(img, budget);
  ASSERT_EQ(f.size(), budget);
  ASSERT_EQ(f.descriptors.rows, budget);
  EXPECT_EQ(f.image_size, img.size());
  for (int c : CellCounts(f, 32, img.size())) EXPECT_LE(c, 2);
  for (int i = 1; i < f.size(); ++i) EXPECT_GE(f.keypoints[i - 1].response, f.keypoints[i].response);
  // Descriptor rows stay aligned with their keypoints (closed form of the tiny model).
  for (int i = 0; i < f.size(); ++i)
    EXPECT_NEAR(f.descriptors.at<float>(i, 0), std::cos(f.keypoints[i].pt.x / 10) / std::sqrt(2.0f), 1e-5);
  // Mask: nothing in the forbidden left half.
  cv::Mat mask(img.size(), CV_8U, cv::Scalar(255));
  mask.colRange(0, 128).setTo(0);
  const auto g = ex.Extract(img, budget, mask);
  EXPECT_GT(g.size(), budget / 2);
  for (const auto& k : g.keypoints) EXPECT_GE(k.pt.x, 127.5f);
  EXPECT_THROW(ex.Extract(img, budget, cv::Mat(10, 10, CV_8U)), DataError);
  EXPECT_THROW(ex.Extract(cv::Mat(), budget), DataError);
  EXPECT_EQ(ex.Extract(img, 0).size(), 0);
}

TEST(LearnedExtractor, InputScaleReturnsKeypointsInFullResolutionPixels) {
  DKVINS_REQUIRE_TINY_MODELS(dir);
  auto model = std::make_shared<const learned::KeypointModel>((dir / "tiny_extractor.pt").string(),
                                                              learned::TorchModelOptions{});
  // Bright 2x2 blocks at even corners: at half resolution each becomes one pixel, a local
  // maximum of the tiny model, whose centre is the block's centre (x + 0.5, y + 0.5).
  cv::Mat img(96, 130, CV_8U, cv::Scalar(10));
  std::vector<cv::Point2f> centres;
  for (int y = 8; y < 88; y += 20)
    for (int x = 10; x < 120; x += 24) {
      img(cv::Rect(x, y, 2, 2)).setTo(cv::Scalar(100 + x + y));
      centres.emplace_back(x + 0.5f, y + 0.5f);
    }
  LearnedExtractorOptions o;
  o.grid_cell_px = 32;
  o.candidate_factor = 1;
  o.score_threshold = 0.2;  // only the blocks
  o.input_scale = 0.5;
  const auto f = LearnedExtractor(model, o).Extract(img, static_cast<int>(centres.size()));
  ASSERT_EQ(f.size(), static_cast<int>(centres.size()));
  EXPECT_EQ(f.image_size, img.size());
  for (const auto& k : f.keypoints) {
    float best = 1e9f;
    for (const auto& c : centres) best = std::min(best, static_cast<float>(cv::norm(k.pt - c)));
    EXPECT_LT(best, 1e-4f) << "keypoint at " << k.pt.x << ", " << k.pt.y;
  }
  // The mask is read in full-resolution pixels: the right half forbidden.
  cv::Mat mask(img.size(), CV_8U, cv::Scalar(255));
  mask.colRange(65, 130).setTo(0);
  const auto g = LearnedExtractor(model, o).Extract(img, static_cast<int>(centres.size()), mask);
  ASSERT_GT(g.size(), 0);
  for (const auto& k : g.keypoints) EXPECT_LT(k.pt.x, 65.0f);
  for (double bad : {0.0, 1.5, -1.0}) {
    o.input_scale = bad;
    EXPECT_THROW(LearnedExtractor(model, o), ConfigError);
  }
}

TEST(LearnedExtractor, RealXFeatSpreadsOverAnEurocImage) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro");
  DKVINS_REQUIRE_BUILT_MODEL(path, "xfeat.pt");
  const auto dir = test::SharedDir() / "data/euroc_v101_micro/mav0/cam0/data";
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir)) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  const cv::Mat img = cv::imread(files.front().string(), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(img.empty());
  LearnedExtractor ex(std::make_shared<const learned::KeypointModel>(path.string(), learned::TorchModelOptions{}),
                      LearnedExtractorOptions{});
  const auto f = ex.Extract(img, 512);
  EXPECT_EQ(f.size(), 512);
  EXPECT_EQ(f.descriptors.cols, 64);
  const auto counts = CellCounts(f, 64, img.size());
  const int max_cell = *std::max_element(counts.begin(), counts.end());
  int occupied = 0;
  for (int c : counts) occupied += c > 0;
  // 12 x 8 cells: at least two thirds occupied, none above 4x the even share (512 / 96 ~ 5.3).
  EXPECT_GE(occupied, 64) << "max per cell " << max_cell;
  EXPECT_LE(max_cell, 22);
  for (int i = 0; i < f.size(); ++i) EXPECT_NEAR(cv::norm(f.descriptors.row(i)), 1.0, 1e-4);
  // Sub-pixel refinement on XFeat's heat: same keypoints in the same order, each moved by at most
  // the window radius (per axis), most of them off the pixel grid.
  LearnedExtractorOptions o;
  o.subpixel_radius = 2;
  LearnedExtractor sub(std::make_shared<const learned::KeypointModel>(path.string(), learned::TorchModelOptions{}),
                       o);
  const auto g = sub.Extract(img, 512);
  ASSERT_EQ(g.size(), f.size());
  int moved = 0;
  for (int i = 0; i < f.size(); ++i) {
    const cv::Point2f d = g.keypoints[i].pt - f.keypoints[i].pt;
    EXPECT_LE(std::abs(d.x), 2.5f);
    EXPECT_LE(std::abs(d.y), 2.0f);
    EXPECT_EQ(g.keypoints[i].response, f.keypoints[i].response);
    moved += std::abs(g.keypoints[i].pt.y - std::round(g.keypoints[i].pt.y)) > 1e-3f;
  }
  EXPECT_GT(moved, f.size() / 2);
}

}  // namespace
}  // namespace dkvins::frontend
