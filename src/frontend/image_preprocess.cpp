#include "frontend/image_preprocess.h"

#include <fmt/format.h>

#include "core/error.h"

namespace dkvins::frontend {

cv::Mat CheckedGray(const cv::Mat& img, const Camera& cam, const std::string& who, const char* which, Timestamp t) {
  if (img.empty()) throw DataError(fmt::format("{}: empty {} image at t={} ns", who, which, t));
  if (img.cols != cam.width() || img.rows != cam.height())
    throw DataError(fmt::format("{}: {} image at t={} ns is {}x{}, calibration says {}x{}", who, which, t, img.cols,
                                img.rows, cam.width(), cam.height()));
  if (img.depth() != CV_8U)
    throw DataError(fmt::format("{}: {} image at t={} ns is not 8-bit (OpenCV depth {})", who, which, t, img.depth()));
  cv::Mat gray;
  if (img.channels() == 1) {
    gray = img;
  } else if (img.channels() == 3) {
    cv::cvtColor(img, gray, cv::COLOR_BGR2GRAY);
  } else if (img.channels() == 4) {
    cv::cvtColor(img, gray, cv::COLOR_BGRA2GRAY);
  } else {
    throw DataError(fmt::format("{}: {} image at t={} ns has {} channels (expected 1, 3 or 4)", who, which, t,
                                img.channels()));
  }
  return gray;
}

ImagePreprocessor::ImagePreprocessor(const FrontendOptions& options)
    : ImagePreprocessor(options, options.EffectiveEqualization()) {}

ImagePreprocessor::ImagePreprocessor(const FrontendOptions& options, const std::string& mode)
    : blur_sigma_(options.blur_sigma), mode_(mode) {
  if (mode_ == "clahe")
    clahe_.emplace(options.clahe_clip_limit, options.clahe_tiles, options.clahe_tiles);
}

cv::Mat ImagePreprocessor::Apply(const cv::Mat& gray) const {
  cv::Mat img = gray;
  if (blur_sigma_ > 0.0) {
    cv::Mat blurred;
    cv::GaussianBlur(img, blurred, cv::Size(0, 0), blur_sigma_, blur_sigma_, cv::BORDER_REFLECT101);
    img = blurred;
  }
  cv::Mat out;
  if (mode_ == "clahe") {
    out = clahe_->Apply(img);
  } else if (mode_ == "global") {
    cv::equalizeHist(img, out);
  } else {
    out = img.data == gray.data ? img.clone() : img;
  }
  return out;
}

cv::Mat BorderMask(const Camera& cam, int border_px) {
  cv::Mat m(cam.height(), cam.width(), CV_8UC1, cv::Scalar(0));
  const int b = border_px;
  if (cam.width() > 2 * b && cam.height() > 2 * b) m(cv::Rect(b, b, cam.width() - 2 * b, cam.height() - 2 * b)).setTo(255);
  return m;
}

}  // namespace dkvins::frontend
