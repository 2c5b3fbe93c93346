#include "frontend/learned_extractor.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numeric>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace dkvins::frontend {

std::vector<int> SpreadOverGrid(const std::vector<float>& scores, const std::vector<int>& cell, int num_cells,
                                int budget) {
  const int n = static_cast<int>(scores.size());
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return scores[a] > scores[b]; });
  if (n <= budget) return order;
  std::vector<int> count(num_cells, 0);
  for (int i = 0; i < n; ++i) ++count[cell[i]];
  // Smallest quota q with sum_c min(count_c, q) >= budget (monotone in q: bisection).
  int lo = 1, hi = *std::max_element(count.begin(), count.end());
  auto filled = [&](int q) {
    long s = 0;
    for (int c : count) s += std::min(c, q);
    return s;
  };
  while (lo < hi) {
    const int mid = (lo + hi) / 2;
    if (filled(mid) >= budget) hi = mid; else lo = mid + 1;
  }
  const int q = lo;
  // Take up to q per cell in score order; candidates at rank q (the last that fills) are the
  // ones trimmed when the total overshoots, lowest score first (they come last in `order`).
  std::vector<int> taken(num_cells, 0), keep, last_rank;
  keep.reserve(budget);
  for (int i : order) {
    const int c = cell[i];
    if (taken[c] >= q) continue;
    ++taken[c];
    (taken[c] == q ? last_rank : keep).push_back(i);
  }
  for (int i : last_rank) {
    if (static_cast<int>(keep.size()) >= budget) break;
    keep.push_back(i);
  }
  std::stable_sort(keep.begin(), keep.end(), [&](int a, int b) { return scores[a] > scores[b]; });
  return keep;
}

cv::Point2f RefineSubpixel(const cv::Mat& score_map, const cv::Point2f& p, int radius) {
  if (radius <= 0 || score_map.empty()) return p;
  const int xi = static_cast<int>(std::lround(p.x)), yi = static_cast<int>(std::lround(p.y));
  const int x0 = std::max(0, xi - radius), x1 = std::min(score_map.cols - 1, xi + radius);
  const int y0 = std::max(0, yi - radius), y1 = std::min(score_map.rows - 1, yi + radius);
  double sw = 0, sx = 0, sy = 0;
  for (int y = y0; y <= y1; ++y) {
    const float* row = score_map.ptr<float>(y);
    for (int x = x0; x <= x1; ++x) {
      const double w = std::max(0.0f, row[x]);
      sw += w;
      sx += w * x;
      sy += w * y;
    }
  }
  if (!(sw > 0)) return p;
  return {static_cast<float>(sx / sw), static_cast<float>(sy / sw)};
}

LearnedExtractor::LearnedExtractor(std::shared_ptr<const learned::KeypointModel> model,
                                   const LearnedExtractorOptions& options)
    : model_(std::move(model)), options_(options) {
  if (!model_) throw ConfigError("learned extractor: no model");
  if (options_.candidate_factor < 1 || options_.grid_cell_px < 1)
    throw ConfigError(fmt::format("learned extractor: candidate_factor and grid_cell_px must be >= 1, got {} and {}",
                                  options_.candidate_factor, options_.grid_cell_px));
  if (!(options_.min_score_ratio >= 0.0 && options_.min_score_ratio <= 1.0))
    throw ConfigError(fmt::format("learned extractor: min_score_ratio must be in [0, 1], got {}",
                                  options_.min_score_ratio));
  if (options_.subpixel_radius < 0 || options_.subpixel_radius > 8)
    throw ConfigError(fmt::format("learned extractor: subpixel_radius must be in [0, 8], got {}",
                                  options_.subpixel_radius));
  if (!(options_.input_scale > 0.0 && options_.input_scale <= 1.0))
    throw ConfigError(fmt::format("learned extractor: input_scale must be in (0, 1], got {}", options_.input_scale));
}

ExtractedFeatures LearnedExtractor::Extract(const cv::Mat& gray, int max_features, const cv::Mat& mask) {
  if (gray.empty() || gray.type() != CV_8UC1)
    throw DataError(fmt::format("{} extractor: expected a non-empty 8-bit gray image, got type {} size {}x{}", name(),
                                gray.type(), gray.cols, gray.rows));
  if (!mask.empty() && (mask.type() != CV_8UC1 || mask.size() != gray.size()))
    throw DataError(fmt::format("{} extractor: mask must be empty or CV_8U {}x{}, got type {} {}x{}", name(),
                                gray.cols, gray.rows, mask.type(), mask.cols, mask.rows));
  ExtractedFeatures f;
  f.type = DescriptorType::kFloat;
  f.image_size = gray.size();
  if (max_features <= 0) {
    f.descriptors = cv::Mat(0, 0, CV_32F);
    return f;
  }
  // The network's input and the map from its pixels back to the image's (per axis: the resized
  // size is rounded).
  cv::Mat input = gray;
  if (options_.input_scale < 1.0) {
    const cv::Size small(std::max(1, static_cast<int>(std::lround(gray.cols * options_.input_scale))),
                         std::max(1, static_cast<int>(std::lround(gray.rows * options_.input_scale))));
    cv::resize(gray, input, small, 0, 0, cv::INTER_AREA);
  }
  const float fx = static_cast<float>(gray.cols) / input.cols, fy = static_cast<float>(gray.rows) / input.rows;
  auto to_image = [&](const cv::Point2f& p) { return cv::Point2f((p.x + 0.5f) * fx - 0.5f, (p.y + 0.5f) * fy - 0.5f); };
  const auto out = model_->Detect(input, options_.candidate_factor * max_features, options_.score_threshold);
  const int cell = options_.grid_cell_px;
  const int cols = (gray.cols + cell - 1) / cell, rows = (gray.rows + cell - 1) / cell;
  std::vector<int> candidates;  // indices into out passing the mask
  std::vector<float> scores;
  std::vector<int> cells;
  // Score floor of the spread: min_score_ratio x the budget-th strongest candidate's score.
  float floor_score = -std::numeric_limits<float>::infinity();
  if (options_.min_score_ratio > 0 && out.size() > max_features) {
    std::vector<float> s = out.scores;
    std::nth_element(s.begin(), s.begin() + (max_features - 1), s.end(), std::greater<float>());
    floor_score = static_cast<float>(options_.min_score_ratio) * s[max_features - 1];
  }
  for (int i = 0; i < out.size(); ++i) {
    if (out.scores[i] < floor_score) continue;
    const cv::Point2f p = to_image(out.keypoints[i]);
    const int x = std::clamp(static_cast<int>(std::lround(p.x)), 0, gray.cols - 1);
    const int y = std::clamp(static_cast<int>(std::lround(p.y)), 0, gray.rows - 1);
    if (!mask.empty() && mask.at<uint8_t>(y, x) == 0) continue;
    candidates.push_back(i);
    scores.push_back(out.scores[i]);
    cells.push_back((y / cell) * cols + x / cell);
  }
  const auto keep = SpreadOverGrid(scores, cells, rows * cols, max_features);
  f.keypoints.reserve(keep.size());
  f.descriptors = cv::Mat(static_cast<int>(keep.size()), out.descriptors.cols, CV_32F);
  for (size_t k = 0; k < keep.size(); ++k) {
    const int i = candidates[keep[k]];
    f.keypoints.emplace_back(to_image(RefineSubpixel(out.score_map, out.keypoints[i], options_.subpixel_radius)),
                             options_.keypoint_size * fx, -1.0f, out.scores[i]);
    out.descriptors.row(i).copyTo(f.descriptors.row(static_cast<int>(k)));
  }
  return f;
}

}  // namespace dkvins::frontend
