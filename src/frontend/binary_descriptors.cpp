#include "core/error.h"
#include "frontend/feature_extractor.h"

namespace dkvins::frontend {

cv::Mat BinarizeDescriptors(const cv::Mat& d) {
  if (d.empty()) return cv::Mat(0, 0, CV_8U);
  if (d.type() != CV_32F) throw DataError("BinarizeDescriptors: expected CV_32F descriptors");
  const int bytes = (d.cols + 7) / 8;
  cv::Mat out = cv::Mat::zeros(d.rows, bytes, CV_8U);
  for (int r = 0; r < d.rows; ++r) {
    const float* src = d.ptr<float>(r);
    unsigned char* dst = out.ptr<unsigned char>(r);
    for (int c = 0; c < d.cols; ++c)
      if (src[c] > 0.f) dst[c / 8] |= static_cast<unsigned char>(1u << (c % 8));
  }
  return out;
}

}  // namespace dkvins::frontend
