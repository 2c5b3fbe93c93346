// Mutual nearest-neighbour matching of float descriptors (learned front-ends): a and b match when
// each is the other's nearest neighbour in L2, the distance is at most max_distance, and
// (optionally) the nearest is clearly closer than the second nearest (Lowe's ratio test,
// IJCV 2004 sec. 7.1). Distances come from one GEMM of the descriptor matrices:
// |a - b|^2 = |a|^2 + |b|^2 - 2 a.b.
#pragma once
#include <string>
#include <vector>

#include "frontend/descriptor_matcher.h"

namespace dkvins::frontend {

struct NnMatcherOptions {
  double max_distance = 1.0;  // L2 bound (unit descriptors: 0 = identical, 2 = opposite)
  double ratio = 1.0;         // d1 < ratio * d2 for the query's best match; 1 = off
};

class NnMatcher : public DescriptorMatcher {
 public:
  explicit NnMatcher(const NnMatcherOptions& options);
  std::string name() const override { return "nn"; }
  // a, b: DescriptorType::kFloat, same width. allowed (optional) restricts candidate pairs: a pair
  // with allowed == 0 is neither matched nor counted as a neighbour. Throws DataError otherwise.
  std::vector<cv::DMatch> Match(const ExtractedFeatures& a, const ExtractedFeatures& b,
                                const cv::Mat& allowed = cv::Mat()) override;

 private:
  NnMatcherOptions options_;
};

}  // namespace dkvins::frontend
