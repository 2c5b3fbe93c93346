// Keypoint detector + descriptor interface shared by the descriptor (ORB/SIFT/AKAZE) and the
// learned (XFeat/ALIKED/DISK) front-ends, and by loop closure (bag-of-words on binary
// descriptors). An extractor only detects and describes; tracking lives in MatchingTracker.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/feature_frame.h"

namespace dkvins::frontend {

struct FrontendOptions;

enum class DescriptorType {
  kBinary,  // CV_8U rows of packed bits, compared by Hamming distance (ORB, AKAZE/MLDB, binarized)
  kFloat,   // CV_32F rows, L2-normalized, compared by L2 / cosine (SIFT, learned)
};

struct ExtractedFeatures {
  std::vector<cv::KeyPoint> keypoints;  // raw (distorted) image pixels; response = detector score
  cv::Mat descriptors;                  // one row per keypoint, index-aligned with keypoints
  DescriptorType type = DescriptorType::kFloat;
  cv::Size image_size;                  // size of the image they were extracted from
  // Filled by a tracker that hands its features on (Tracker::LastLeftFeatures): the output track
  // of each keypoint (0: none), index-aligned with keypoints; empty from an extractor.
  std::vector<FeatureId> track_ids;

  int size() const { return static_cast<int>(keypoints.size()); }
};

class FeatureExtractor {
 public:
  virtual ~FeatureExtractor();
  virtual std::string name() const = 0;
  virtual DescriptorType descriptor_type() const = 0;
  // gray: 8-bit single-channel image (already preprocessed). Returns at most max_features
  // keypoints, spread over the image. mask: empty, or CV_8U of the image size where 0 forbids
  // detection (used to leave room around existing tracks). Bad input throws DataError.
  virtual ExtractedFeatures Extract(const cv::Mat& gray, int max_features, const cv::Mat& mask = cv::Mat()) = 0;
};

// Extractor named by options.tracker ("orb", "sift", "akaze", "xfeat", "aliked", "disk");
// throws ConfigError for other names or when a model cannot be loaded (the message says why).
std::unique_ptr<FeatureExtractor> MakeFeatureExtractor(const FrontendOptions& options);

}  // namespace dkvins::frontend

namespace dkvins::frontend {

// One bit per dimension of float descriptors (bit i of a row = d_i > 0), packed into bytes
// LSB first: CV_32F N x D -> CV_8U N x ceil(D / 8). For bag-of-words on learned descriptors.
cv::Mat BinarizeDescriptors(const cv::Mat& float_descriptors);

}  // namespace dkvins::frontend
