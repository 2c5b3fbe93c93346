// The image panel's picture: the raw left image downscaled to at most `max_width` pixels wide and
// encoded as JPEG, on the server's thread (never the pipeline's). Encoded once per frame version
// and shared by every client that asks for that version.
#pragma once
#include <cstdint>
#include <mutex>
#include <string>

#include <opencv2/core.hpp>

namespace dkvins::viewer {

std::string EncodeJpeg(const cv::Mat& image, int max_width, int quality);

class JpegCache {
 public:
  explicit JpegCache(int max_width = 480, int quality = 80) : max_width_(max_width), quality_(quality) {}
  // The JPEG of `image` (frame `version`); empty string for an empty image.
  std::string Get(const cv::Mat& image, std::uint64_t version);

 private:
  int max_width_, quality_;
  std::mutex mutex_;
  std::uint64_t version_ = 0;
  std::string jpeg_;
};

}  // namespace dkvins::viewer
