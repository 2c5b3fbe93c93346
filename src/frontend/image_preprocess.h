// Image checks and preprocessing shared by the trackers: validate the input (size, depth,
// channels), convert to gray, then optional Gaussian blur and histogram equalisation
// (FrontendOptions: blur_sigma, equalize / equalization, clahe_*).
#pragma once
#include <optional>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "camera/camera.h"
#include "core/time.h"
#include "frontend/clahe.h"
#include "frontend/frontend_options.h"

namespace dkvins::frontend {

// 8-bit gray version of a 1, 3 (BGR) or 4 (BGRA) channel 8-bit image of the calibrated size: the
// image itself when it is gray (a view, to be read only: ImagePreprocessor::Apply never returns
// a view of its input), else a converted copy. Throws DataError naming who, which image and t otherwise.
cv::Mat CheckedGray(const cv::Mat& img, const Camera& cam, const std::string& who, const char* which, Timestamp t);

class ImagePreprocessor {
 public:
  // mode: none | clahe | global (default: options.EffectiveEqualization()).
  explicit ImagePreprocessor(const FrontendOptions& options);
  ImagePreprocessor(const FrontendOptions& options, const std::string& mode);
  // Blur then equalise a gray image (returns a new buffer).
  cv::Mat Apply(const cv::Mat& gray) const;

 private:
  double blur_sigma_ = 0.0;
  std::string mode_;  // none | clahe | global
  std::optional<Clahe> clahe_;
};

// Border mask: 0 within border_px of the image edge, 255 inside.
cv::Mat BorderMask(const Camera& cam, int border_px);

}  // namespace dkvins::frontend
