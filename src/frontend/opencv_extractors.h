// OpenCV feature extractors: ORB (Rublee et al., ICCV 2011), SIFT (Lowe, IJCV 2004) and AKAZE
// (Alcantarilla et al., BMVC 2013), behind the FeatureExtractor interface. Keypoints are spread
// over the image by grid bucketing (best response of every cell first, then the second best
// ...) up to the requested budget.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include <opencv2/features2d.hpp>

#include "frontend/descriptor_options.h"
#include "frontend/feature_extractor.h"

namespace dkvins::frontend {

class OpenCvExtractor : public FeatureExtractor {
 public:
  // kind: "orb", "sift" or "akaze"; throws ConfigError for other names or invalid options.
  OpenCvExtractor(const std::string& kind, const DescriptorOptions& options);

  std::string name() const override { return kind_; }
  DescriptorType descriptor_type() const override;
  // At most min(max_features, own budget) keypoints (ORB: orb_features; SIFT: sift_features
  // when > 0). gray must be non-empty 8-bit single channel, mask empty or CV_8U of its size (DataError).
  ExtractedFeatures Extract(const cv::Mat& gray, int max_features, const cv::Mat& mask = cv::Mat()) override;

 private:
  std::string kind_;
  int bucket_px_ = 0;
  double separation_px_ = 0.0;
  int budget_ = 0;  // own cap on keypoints (ORB: orb_features), 0 = only the caller's
  cv::Ptr<cv::Feature2D> detector_;
};

// Indices of at most budget keypoints spread over a width x height image: cells of cell_px
// (0 = chosen so that there are about budget / 4 cells), best response of every cell first.
// A keypoint closer than min_separation_px to a stronger kept one is dropped (the same corner
// found on several pyramid levels or with several orientations would otherwise defeat the
// ratio test). Deterministic (ties broken by position, size, angle, then index). Returned in
// selection order.
std::vector<int> SpreadKeypoints(const std::vector<cv::KeyPoint>& keypoints, cv::Size image_size, int budget,
                                 int cell_px = 0, double min_separation_px = 0.0);

}  // namespace dkvins::frontend
