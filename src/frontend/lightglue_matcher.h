// DescriptorMatcher over a LightGlue-family model (learned/lightglue_model.h). Its matches are
// reliable enough that temporal RANSAC may be skipped (geometric_quality). `allowed` cannot
// restrict the network's attention, so forbidden pairs are removed from its output.
#pragma once
#include <memory>
#include <string>

#include "frontend/descriptor_matcher.h"
#include "learned/lightglue_model.h"

namespace dkvins::frontend {

class LightGlueMatcher : public DescriptorMatcher {
 public:
  LightGlueMatcher(std::shared_ptr<const learned::LightGlueModel> model, const learned::LightGlueParams& params,
                   std::string name = "lightglue");
  std::string name() const override { return name_; }
  // distance = 1 - match score. a, b: kFloat descriptors of the same width; image size from a.
  std::vector<cv::DMatch> Match(const ExtractedFeatures& a, const ExtractedFeatures& b,
                                const cv::Mat& allowed = cv::Mat()) override;
  bool geometric_quality() const override { return true; }
  int last_layers_used() const { return last_layers_used_; }

 private:
  std::shared_ptr<const learned::LightGlueModel> model_;
  learned::LightGlueParams params_;
  std::string name_;
  int last_layers_used_ = 0;
};

}  // namespace dkvins::frontend
