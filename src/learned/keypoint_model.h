// A learned keypoint detector + descriptor (XFeat, ALIKED, DISK) exported to TorchScript under the
// extractor contract:
//   forward(image [1,1,H,W] float32 gray in [0,1], top_k: int, score_threshold: float)
//     -> (keypoints [N,2] float32 (x, y) px, scores [N], descriptors [N,D] L2-normalized,
//         score_map [1,1,H,W]),  N <= top_k, sorted by decreasing score.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "learned/torch_model.h"

namespace dkvins::learned {

struct KeypointOutput {
  std::vector<cv::Point2f> keypoints;  // (x, y) image pixels
  std::vector<float> scores;           // index-aligned with keypoints, decreasing
  cv::Mat descriptors;                 // CV_32F N x D, L2-normalized rows
  cv::Mat score_map;                   // CV_32F H x W
  int size() const { return static_cast<int>(keypoints.size()); }
};

class KeypointModel {
 public:
  // Throws ConfigError (see TorchModel).
  KeypointModel(const std::string& path, const TorchModelOptions& options);
  ~KeypointModel();

  // gray: non-empty CV_8UC1. Throws DataError on bad input or outputs off the contract.
  KeypointOutput Detect(const cv::Mat& gray, int top_k, double score_threshold) const;

  const std::string& path() const;

 private:
  std::unique_ptr<TorchModel> model_;
};

// The image as the [1,1,H,W] float32 tensor in [0,1] of the contract.
HostTensor GrayToTensor(const cv::Mat& gray);

}  // namespace dkvins::learned
