#include "viewer/jpeg_frame.h"

#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/elapsed.h"

namespace dkvins::viewer {

std::string EncodeJpeg(const cv::Mat& image, int max_width, int quality) {
  if (image.empty()) return {};
  cv::Mat small = image;
  if (image.cols > max_width) {
    const double s = static_cast<double>(max_width) / image.cols;
    cv::resize(image, small, cv::Size(), s, s, cv::INTER_AREA);
  }
  std::vector<uchar> buf;
  cv::imencode(".jpg", small, buf, {cv::IMWRITE_JPEG_QUALITY, quality});
  return std::string(buf.begin(), buf.end());
}

std::string JpegCache::Get(const cv::Mat& image, std::uint64_t version, std::uint64_t* served) {
  std::lock_guard<std::mutex> lock(mutex_);
  const bool too_soon = !jpeg_.empty() && SecondsSince(encoded_at_) < min_interval_s_;
  if ((version != version_ || jpeg_.empty()) && !too_soon) {
    jpeg_ = EncodeJpeg(image, max_width_, quality_);
    version_ = version;
    encoded_at_ = std::chrono::steady_clock::now();
  }
  if (served) *served = version_;
  return jpeg_;
}

}  // namespace dkvins::viewer
