// The image panel's picture: the raw left image downscaled to at most `max_width` pixels wide and
// encoded as JPEG, on the server's thread (never the pipeline's). Encoded once per frame version
// and shared by every client that asks for that version, and at most `max_hz` times a second
// (asked sooner, the previous picture is served: the panel runs at <= max_hz, the encoder's CPU
// stays bounded whatever the clients do).
#pragma once
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

#include <opencv2/core.hpp>

namespace dkvins::viewer {

std::string EncodeJpeg(const cv::Mat& image, int max_width, int quality);

class JpegCache {
 public:
  explicit JpegCache(int max_width = 376, int quality = 80, double max_hz = 10)
      : max_width_(max_width), quality_(quality), min_interval_s_(max_hz > 0 ? 1.0 / max_hz : 0.0) {}
  // The JPEG of `image` (frame `version`), or of an older version when the last encoding was
  // less than 1/max_hz ago; empty string for an empty image. *served: the version returned.
  std::string Get(const cv::Mat& image, std::uint64_t version, std::uint64_t* served = nullptr);

 private:
  int max_width_, quality_;
  double min_interval_s_;
  std::chrono::steady_clock::time_point encoded_at_{};
  std::mutex mutex_;
  std::uint64_t version_ = 0;
  std::string jpeg_;
};

}  // namespace dkvins::viewer
