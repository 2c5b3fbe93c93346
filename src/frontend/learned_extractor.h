// FeatureExtractor over a learned keypoint model (XFeat / ALIKED / DISK, see learned/).
// The model is asked for candidate_factor x the budget; candidates outside the mask, and those
// weaker than min_score_ratio x the budget-th strongest, are dropped; the budget is spread over
// a grid: every cell gets the same quota, raised until the budget is used (water filling), so no
// cell holds more than its share while textureless cells leave their share to the others.
// (The floor matters: on the real EuRoC stereo pairs, spreading the budget over all 4x
// candidates put weak, ambiguous keypoints into low-texture cells and cut the share of XFeat's
// stereo matches within 1 px of the epipolar line from 58 % to 46 %, ALIKED-n16's from 97 % to
// 89 %; tests/learned/stereo_real_test.cpp.)
#pragma once
#include <memory>
#include <string>

#include "frontend/feature_extractor.h"
#include "learned/keypoint_model.h"

namespace dkvins::frontend {

struct LearnedExtractorOptions {
  std::string name = "learned";  // reported by name(), e.g. "xfeat", "aliked-n16"
  double score_threshold = 0.0;  // passed to the model
  int candidate_factor = 4;      // model top_k = candidate_factor * budget
  int grid_cell_px = 64;         // side of the bucketing cells
  double min_score_ratio = 0.0;  // in [0, 1]; 0 = every candidate may fill the grid
  float keypoint_size = 8.0f;    // cv::KeyPoint::size written for the keypoints
  // Sub-pixel refinement of models whose keypoints lie on the pixel grid and whose score map is
  // non-negative (XFeat's heat): the soft-argmax of the score map in the (2r+1)^2 window around
  // each keypoint; 0 = off.
  int subpixel_radius = 0;
  // The network sees the image resized by this factor (INTER_AREA), in (0, 1]; keypoints come
  // back in full-resolution pixels (pixel centres map as (u + 0.5) / s - 0.5). 0.5 is ~4x less
  // inference; the tracker's LK refinement (refine_lk) then works at full resolution.
  double input_scale = 1.0;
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
// Soft-argmax refinement: the score-weighted mean position of the pixels of score_map (CV_32F)
// within `radius` of round(p) (the window is clipped to the image; negative scores weigh 0).
// Returns p unchanged when radius <= 0 or the window has no positive score. The centroid of a
// peak's neighbourhood is the expected position under the score read as a distribution over
// pixels (the soft-argmax of ALIKED's DKD, Zhao et al. 2023, eq. 3, without its temperature).
cv::Point2f RefineSubpixel(const cv::Mat& score_map, const cv::Point2f& p, int radius);

std::vector<int> SpreadOverGrid(const std::vector<float>& scores, const std::vector<int>& cell, int num_cells,
                                int budget);

}  // namespace dkvins::frontend
