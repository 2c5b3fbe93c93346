// FeatureExtractor over a learned keypoint model (XFeat / ALIKED / DISK, see learned/).
// The model is asked for candidate_factor x the budget; candidates outside the mask are
// dropped and the budget is spread over a grid: every cell gets the same quota, raised until
// the budget is used (water filling), so no cell holds more than its share while textureless
// cells leave their share to the others.
#pragma once
#include <memory>
#include <string>

#include "frontend/feature_extractor.h"
#include "learned/keypoint_model.h"

namespace dkvins {

struct LearnedExtractorOptions {
  std::string name = "learned";  // reported by name(), e.g. "xfeat", "aliked-n16"
  double score_threshold = 0.0;  // passed to the model
  int candidate_factor = 4;      // model top_k = candidate_factor * budget
  int grid_cell_px = 64;         // side of the bucketing cells
  float keypoint_size = 8.0f;    // cv::KeyPoint::size written for the keypoints
};

class LearnedExtractor : public FeatureExtractor {
 public:
  LearnedExtractor(std::shared_ptr<const learned::KeypointModel> model, const LearnedExtractorOptions& options);
  std::string name() const override { return options_.name; }
  DescriptorType descriptor_type() const override { return DescriptorType::kFloat; }
  ExtractedFeatures Extract(const cv::Mat& gray, int max_features, const cv::Mat& mask = cv::Mat()) override;

 private:
  std::shared_ptr<const learned::KeypointModel> model_;
  LearnedExtractorOptions options_;
};

// Indices (into scores, which need not be sorted) that keep at most `budget` candidates with at
// most q per cell, q the smallest quota that fills the budget; highest scores first inside each
// cell, and the kept set sorted by decreasing score. cell[i] is the cell index of candidate i.
std::vector<int> SpreadOverGrid(const std::vector<float>& scores, const std::vector<int>& cell, int num_cells,
                                int budget);

}  // namespace dkvins
