// Brute-force descriptor matcher with Lowe's ratio test (Lowe, IJCV 2004, sec. 7.1) and an
// optional cross-check (mutual nearest neighbours). Hamming distance for binary descriptors
// (Hamming2 for ORB with WTA_K 3 or 4), L2 for float ones. Candidates can be restricted by
// the `allowed` mask, which also restricts the second-nearest neighbour of the ratio test.
#pragma once
#include <string>
#include <vector>

#include "frontend/descriptor_matcher.h"

namespace dkvins::frontend {

enum class MatchNorm {
  kAuto,      // Hamming for DescriptorType::kBinary, L2 for kFloat
  kHamming,
  kHamming2,  // 2-bit cells (ORB WTA_K 3/4)
  kL2,
};

class BruteForceMatcher : public DescriptorMatcher {
 public:
  // ratio in (0, 1]: best < ratio * second best (1 = no ratio test); a query with a single
  // allowed candidate passes. Throws ConfigError for a ratio outside (0, 1].
  BruteForceMatcher(double ratio, bool cross_check, MatchNorm norm = MatchNorm::kAuto);

  std::string name() const override { return "bf"; }
  // Throws DataError when the descriptors of a and b differ in type or width, or when allowed
  // is neither empty nor CV_8U a.size() x b.size().
  std::vector<cv::DMatch> Match(const ExtractedFeatures& a, const ExtractedFeatures& b,
                                const cv::Mat& allowed = cv::Mat()) override;

 private:
  double ratio_;
  bool cross_check_;
  MatchNorm norm_;
};

}  // namespace dkvins::frontend
