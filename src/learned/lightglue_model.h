// A LightGlue-family matcher (LighterGlue for XFeat, LightGlue for DISK / ALIKED / SuperPoint)
// exported to TorchScript under the matcher contract:
//   forward(kpts0 [N,2] px, kpts1 [M,2] px, desc0 [N,D], desc1 [M,D], image_size [2] float (w, h),
//           depth_confidence: float, width_confidence: float, filter_threshold: float)
//     -> (matches [K,2] int64, scores [K] float32, layers_used [] int64)
#pragma once
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "learned/torch_model.h"

namespace dkvins::learned {

struct LightGlueParams {
  double depth_confidence = 0.95;  // early exit once this fraction of points is confident; < 0 disables
  double width_confidence = 0.99;  // point pruning threshold; < 0 disables
  double filter_threshold = 0.1;   // minimum match score
};

struct LightGlueOutput {
  std::vector<cv::Vec2i> matches;  // (index in set 0, index in set 1), each index at most once
  std::vector<float> scores;       // index-aligned with matches
  int layers_used = 0;
};

class LightGlueModel {
 public:
  LightGlueModel(const std::string& path, const TorchModelOptions& options);  // throws ConfigError
  ~LightGlueModel();

  // descriptors: CV_32F rows of the same width. Throws DataError on bad input or outputs.
  LightGlueOutput Match(const std::vector<cv::Point2f>& kpts0, const std::vector<cv::Point2f>& kpts1,
                        const cv::Mat& desc0, const cv::Mat& desc1, cv::Size image_size,
                        const LightGlueParams& params) const;

  const std::string& path() const;

 private:
  std::unique_ptr<TorchModel> model_;
};

}  // namespace dkvins::learned
