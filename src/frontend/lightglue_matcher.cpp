#include "frontend/lightglue_matcher.h"

#include <fmt/format.h>

#include "core/error.h"

namespace dkvins::frontend {
namespace {

std::vector<cv::Point2f> Points(const ExtractedFeatures& f) {
  std::vector<cv::Point2f> p(f.keypoints.size());
  for (size_t i = 0; i < p.size(); ++i) p[i] = f.keypoints[i].pt;
  return p;
}

}  // namespace

LightGlueMatcher::LightGlueMatcher(std::shared_ptr<const learned::LightGlueModel> model,
                                   const learned::LightGlueParams& params, std::string name)
    : model_(std::move(model)), params_(params), name_(std::move(name)) {
  if (!model_) throw ConfigError("lightglue matcher: no model");
}

std::vector<cv::DMatch> LightGlueMatcher::Match(const ExtractedFeatures& a, const ExtractedFeatures& b,
                                                const cv::Mat& allowed) {
  if (a.type != DescriptorType::kFloat || b.type != DescriptorType::kFloat)
    throw DataError(fmt::format("{} matcher: needs float descriptors", name_));
  if (!allowed.empty() && (allowed.type() != CV_8U || allowed.rows != a.size() || allowed.cols != b.size()))
    throw DataError(fmt::format("{} matcher: allowed must be CV_8U {}x{}", name_, a.size(), b.size()));
  last_layers_used_ = 0;
  if (a.size() == 0 || b.size() == 0) return {};
  const cv::Size size = a.image_size.area() > 0 ? a.image_size : b.image_size;
  const auto r = model_->Match(Points(a), Points(b), a.descriptors, b.descriptors, size, params_);
  last_layers_used_ = r.layers_used;
  std::vector<cv::DMatch> out;
  out.reserve(r.matches.size());
  for (size_t k = 0; k < r.matches.size(); ++k) {
    const int i = r.matches[k][0], j = r.matches[k][1];
    if (!allowed.empty() && allowed.at<uint8_t>(i, j) == 0) continue;
    out.emplace_back(i, j, 1.0f - r.scores[k]);
  }
  return out;
}

}  // namespace dkvins::frontend
