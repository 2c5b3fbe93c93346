// Matches two sets of extracted features. Implementations: brute force with ratio test and
// cross-check (OpenCV descriptors), mutual nearest neighbour (learned descriptors), LightGlue.
#pragma once
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "frontend/feature_extractor.h"

namespace dkvins::frontend {

class DescriptorMatcher {
 public:
  virtual ~DescriptorMatcher();
  virtual std::string name() const = 0;
  // Matches a (query) against b (train): queryIdx indexes a, trainIdx indexes b, each index used
  // at most once; distance is the descriptor distance (or 1 - score for learned matchers).
  // allowed: empty, or CV_8U a.size() x b.size() where 0 forbids a pair (e.g. outside the
  // epipolar band); matchers that cannot restrict candidates may ignore it, so callers still
  // verify geometry afterwards.
  virtual std::vector<cv::DMatch> Match(const ExtractedFeatures& a, const ExtractedFeatures& b,
                                        const cv::Mat& allowed = cv::Mat()) = 0;
  // True when matches are reliable enough that temporal RANSAC may be skipped (LightGlue).
  virtual bool geometric_quality() const { return false; }
};

}  // namespace dkvins::frontend
